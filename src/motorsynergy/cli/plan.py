"""``motorsynergy plan PLAN --scale S``: every run of a plan and what it costs here, before running it.

Prints one line per run (seeds, env steps, checkpoints, hours on one core at this machine's
measured speed, disk) and the totals: the wall time with ``--jobs N`` processes on this machine,
and with the seeds of each run vmapped on one GPU when a GPU speed has been measured. The speed of
each learner shape is measured once (10-30 s each) and cached (docs/reproducing.md, "Cost").
``--vmap-seeds`` costs the jobs ``reproduce --vmap-seeds`` runs, one process per run with its seeds
vmapped, at their own measured speed.
"""

from __future__ import annotations

import argparse

__all__ = ["DESCRIPTION", "HELP", "add_arguments", "handle"]

HELP = "list a plan's runs and their cost (steps, hours, disk)"

DESCRIPTION = """Print every run of a plan (a shipped one: paper1, paper2, paper3, or a TOML file) at a scale,
with its cost on this machine: env steps, hours at the measured speed, disk; then the totals.
The speed of each distinct learner shape is measured once here (10-30 s each) and cached."""


def _gb(n: float) -> str:
    return f"{n / 1e9:.2f} GB" if n >= 1e8 else f"{n / 1e6:.0f} MB"


def _duration(seconds: float | None) -> str:
    """``42 s``, ``3 min 05 s``, ``190 h 12 min``: a small plan's minutes are not ``0.00 h``."""
    from motorsynergy.experiments.progress import format_seconds

    return "not measured" if seconds is None else format_seconds(seconds)


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.rollouts.dispatch import prefer_single_threaded_xla

    prefer_single_threaded_xla()  # the speed is measured as the jobs will run: single-threaded
    from motorsynergy.experiments.cost import plan_costs, plan_job_seconds
    from motorsynergy.experiments.executors.local import reuses_workers
    from motorsynergy.experiments.plan_file import load_plan
    from motorsynergy.experiments.schedule import last_finish

    plan = load_plan(args.plan)
    scales = [args.scale] if args.scale else list(plan.scales)
    print(f"{plan.title}\n  file {plan.path}")
    for scale in scales:
        plan.check_scale(scale)
        print(f"\nscale {scale}: {plan.scale_descriptions.get(scale, '')}")
        print(f"  experiment folder {args.results}/{plan.experiment(scale)}")
        from motorsynergy.experiments.reproduce import check_plan_jobs

        check_plan_jobs(plan.jobs(scale, args.results))  # every stage's settings, before any cost
        vmapped = bool(args.vmap_seeds)

        def measuring(job: object, why: str) -> None:
            seeds = job.all_seeds  # type: ignore[attr-defined]
            several = f", {len(seeds)} seeds in one process" if len(seeds) > 1 else ""
            print(f"  (measuring the speed of {job.config.env_id} {job.config.algo}{several} on this machine"  # type: ignore[attr-defined]
                  f"{': ' + why if why else ''} ...)", flush=True)

        jobs, speedup = args.jobs, None
        if jobs == "auto":
            from motorsynergy.experiments.concurrency import choose_jobs, describe

            def measuring_jobs(job: object) -> None:
                print("  (measuring how many jobs side by side are fastest here, about a minute per count ...)",
                      flush=True)

            jobs, entry = choose_jobs(plan, scale, args.results, measure=not args.no_measure,
                                      on_measure=measuring_jobs)
            print(f"  {describe(jobs, entry)}")
            if entry is not None:  # N jobs are not always N times as fast: use the measured aggregate
                speedup = float(entry["rates"][str(jobs)]) / float(entry["rates"]["1"])
        costs = plan_costs(plan, scale, args.results, measure=not args.no_measure, on_measure=measuring,
                           workers=int(jobs), remeasure=args.remeasure, vmap_seeds=vmapped,
                           learner_state=args.learner_state)
        by_run: dict[str, list] = {}
        for cost in costs:
            by_run.setdefault(cost.job.run, []).append(cost)
        width = max(len(r) for r in by_run)
        per = "time/run" if vmapped else "time/seed"  # a vmapped job is every seed of its run
        print(f"  {'run':<{width}}  {'env id':<32} {'algo':<5} {'seeds':<10} {'steps/seed':>10} "
              f"{'ckpts':>5} {per:>12} {'disk':>9}")
        for run, items in by_run.items():
            first = items[0]
            seeds = ",".join(str(s) for c in items for s in c.job.all_seeds)
            print(f"  {run:<{width}}  {first.job.config.env_id:<32} {first.job.config.algo:<5} {seeds:<10} "
                  f"{first.env_steps // len(first.job.all_seeds):>10,} {first.checkpoints:>5} "
                  f"{_duration(first.seconds):>12} "
                  f"{_gb(sum(c.disk_bytes for c in items)):>9}")
        steps = sum(c.env_steps for c in costs)
        known = [c.seconds for c in costs if c.seconds is not None]
        # reproduce's local workers run job after job: the start of a fresh process once per worker
        job_seconds = plan_job_seconds(costs, int(jobs), reused=reuses_workers())
        core_hours = job_seconds / 3600
        one_a_run = " (one a run, its seeds vmapped)" if vmapped else ""
        print(f"  total: {len(by_run)} runs, {len(costs)} jobs{one_a_run}, {steps:,} training env steps, "
              f"{sum(c.rollout_steps for c in costs):,} rollout steps, {_gb(sum(c.disk_bytes for c in costs))}")
        if len(known) < len(costs):  # a sum over some jobs is not the plan's cost: say so, print none
            print(f"  CPU: unknown: {len(costs) - len(known)} of {len(costs)} job(s) have no measured speed "
                  "(run without --no-measure)")
        else:
            scaled = sorted({round(c.scaled_by, 2) for c in costs if c.scaled_by is not None})
            # a recorded ratio already holds the contention of that many jobs side by side
            parallel = speedup if speedup is not None and not scaled else jobs
            how = (f"measured {speedup:.2f}x one job" if speedup is not None and not scaled
                   else "one single-threaded job per worker at a time")
            if reuses_workers():
                how += ", each worker's process started once"
            if vmapped:
                how += ", the seeds of each run vmapped in it (reproduce --vmap-seeds)"
            if scaled:
                how += (f"; scaled by {', '.join(f'{r:.2f}' for r in scaled)}: what the last reproduce's jobs "
                        f"of the same shape took, {jobs} side by side, against this measurement")
            finish = last_finish(plan.experiment(scale))
            then = (f"then the summary, report, figures and claims ({_duration(finish)} the last time here)"
                    if finish is not None else "then the summary, report, figures and claims")
            print(f"  CPU: {core_hours:.2f} core-hours; with --jobs {jobs}: about "
                  f"{_duration(job_seconds / parallel)} of jobs on this machine ({how}), {then}")
        _print_speed_age(costs)
        _print_gpu(args.gpu_speed, by_run)
        _print_power(plan, scale)
    return 0


def _print_speed_age(costs: list) -> None:
    """How old the speeds behind the estimate are: this machine's speed drifts (docs/reproducing.md)."""
    ages = [c.speed_age_s for c in costs if c.speed_age_s is not None]
    if ages:
        print(f"  speeds from {_duration(max(ages))} ago at the oldest (measurement, or the last reproduce's "
              "jobs); a shared machine's speed drifts: --remeasure measures them now")


def _print_gpu(gpu_speed: float | None, by_run: dict[str, list]) -> None:
    if gpu_speed:
        steps_per_seed = (items[0].env_steps // len(items[0].job.all_seeds) for items in by_run.values())
        gpu_seconds = sum(steps_per_seed) / gpu_speed
        gpu = f"about {_duration(gpu_seconds)} at {gpu_speed:g} steps/s per vmapped process, runs in turn"
    else:
        gpu = "no GPU speed measured here (pass --gpu-speed; docs/benchmarks.md)"
    print(f"  GPU, the seeds of each run vmapped in one process ({len(by_run)} processes): {gpu}")


def _print_power(plan: object, scale: str) -> None:
    """Each claim test's minimum detectable effect at this scale's seeds (docs/reproducing.md, 'Power')."""
    from motorsynergy.experiments.claims import POWER, design_power

    rows = design_power(plan, scale)  # type: ignore[arg-type]
    if not rows:
        return
    print(f"  claims: the smallest effect each test finds with power {POWER:.1f} (d = effect / seed-to-seed sd; "
          "a correlation claim's effect is mean Fisher z)")
    for r in rows:
        n = " vs ".join(str(k) for k in r["n"])
        mark = " (primary)" if r["primary"] else ""
        d = "too few seeds" if r["mde_d"] != r["mde_d"] else f"d >= {r['mde_d']:.2f}"
        print(f"    {r['claim']}{mark} [{r['label']}]: {n} seeds, one-sided alpha {r['alpha']:.3g}: {d}")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("plan", help="paper1, paper2, paper3, or a plan TOML file (docs/reproducing.md)")
    parser.add_argument("--scale", default=None, help="one scale (default: every scale of the plan)")
    parser.add_argument("--results", default="results", help="results root (default results)")
    from motorsynergy.experiments.concurrency import jobs_argument

    parser.add_argument("--jobs", type=jobs_argument, default=2,
                        help="processes side by side for the wall time (default 2), or 'auto': the number "
                        "measured fastest on this machine (measured once, then cached)")
    measuring = parser.add_mutually_exclusive_group()
    measuring.add_argument("--remeasure", action="store_true",
                           help="measure every learner shape's speed now, however recent the cached one "
                           "(this VM's speed once moved 1.5x within 2 hours; docs/reproducing.md)")
    measuring.add_argument("--no-measure", action="store_true",
                           help="do not measure speeds; use the cached ones only, however old")
    parser.add_argument("--vmap-seeds", action="store_true",
                        help="cost the plan as reproduce --vmap-seeds runs it: one process per run, its seeds "
                        "stacked and vmapped (measured as such: at 64x64 faster per core than one seed a "
                        "process, docs/benchmarks.md section 15)")
    from motorsynergy.rl.common.config import LEARNER_STATES

    parser.add_argument("--learner-state", choices=LEARNER_STATES, default=None,
                        help="cost the plan as reproduce --learner-state runs it (a flat learner state is "
                        "a learner shape of its own, measured as such); default: as the plan says")
    parser.add_argument("--gpu-speed", type=float, default=None, metavar="STEPS_PER_S",
                        help="env-steps/s of one vmapped process on your GPU, for the GPU estimate")
