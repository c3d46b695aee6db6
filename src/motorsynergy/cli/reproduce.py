"""``motorsynergy reproduce PLAN --scale S --jobs N``: every run of a paper, then its report, figures and claims.

A thin call to :func:`motorsynergy.experiments.reproduce.reproduce`. Stop it at any time and run the
same command again: finished runs are skipped, interrupted ones resume from their last checkpoint.
"""

from __future__ import annotations

import argparse

__all__ = ["DESCRIPTION", "HELP", "add_arguments", "handle"]

HELP = "run a paper's plan at a scale (resumable, --jobs, Ray)"

DESCRIPTION = """Run every job of a plan (paper1, paper2, paper3, or a TOML file) at a scale: train -> collect ->
analyze for each (run, seed), --jobs at a time, one single-threaded process each; then summarize, write
the report, the plan's group figures and the claims table (claims.md) in RESULTS/<plan>-<scale>.
Run the same command again after an interruption: finished work is skipped, the rest resumes.
`motorsynergy plan PLAN --scale S` shows what it will cost first."""


def handle(args: argparse.Namespace) -> int:
    import sys

    from motorsynergy.experiments.reproduce import reproduce

    if args.jobs == "auto":
        from motorsynergy.experiments.concurrency import choose_jobs, describe
        from motorsynergy.experiments.plan_file import load_plan
        from motorsynergy.rollouts.dispatch import prefer_single_threaded_xla

        prefer_single_threaded_xla()
        plan = load_plan(args.plan)

        def measuring(job: object) -> None:
            print(f"measuring how many jobs side by side are fastest here ({job.run}, about a minute per "  # type: ignore[attr-defined]
                  "count) ...", flush=True)

        args.jobs, entry = choose_jobs(plan, args.scale, args.results, on_measure=measuring)
        print(describe(args.jobs, entry), flush=True)
    try:
        result = reproduce(args.plan, args.scale, results=args.results, jobs=args.jobs, executor=args.executor,
                           address=args.address, only=args.only or (), stream=sys.stdout,
                           vmap_seeds=args.vmap_seeds, learner_state=args.learner_state)
    except KeyboardInterrupt:
        print("interrupted: run the same command again to continue (finished work is kept)")
        return 130
    if result.failures:
        print(f"{len(result.failures)} job(s) failed; the commands above retry each")
        return 1
    if result.report is not None:
        print(f"report {result.report}")
    if result.claims is not None:
        print(f"claims {result.claims}")
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("plan", help="paper1, paper2, paper3, or a plan TOML file (docs/reproducing.md)")
    parser.add_argument("--scale", required=True, help="smoke, quick, paper, or a scale of the plan file")
    from motorsynergy.experiments.concurrency import jobs_argument

    parser.add_argument("--jobs", type=jobs_argument, default=1,
                        help="processes side by side (default 1), or 'auto': the number measured fastest on "
                        "this machine (cached; one-job-per-core is not always fastest: docs/reproducing.md)")
    parser.add_argument("--results", default="results", help="results root (default results)")
    parser.add_argument("--executor", choices=("local", "ray"), default="local",
                        help="local worker processes, each running job after job (default), or tasks on a Ray "
                        "cluster")
    parser.add_argument("--address", default=None,
                        help="Ray cluster address (ray start --head prints it; default: a local Ray)")
    parser.add_argument("--only", nargs="+", metavar="RUN[:SEED]", default=None,
                        help="run only these jobs (the failure list prints such commands)")
    parser.add_argument("--vmap-seeds", action=argparse.BooleanOptionalAction, default=None,
                        help="train the seeds of each run in one process, stacked and vmapped (on a CPU "
                        "too, unless the scale says seed_batching = \"loop\"; equal to one-seed runs up to "
                        "float rounding); default: as the scale says (vmap_seeds = true in the gpu scales), "
                        "when JAX finds a GPU")
    from motorsynergy.rl.common.config import LEARNER_STATES

    parser.add_argument("--learner-state", choices=LEARNER_STATES, default=None,
                        help="the learner state's layout in every job: flat (three buffers) trains 64x64 "
                        "networks about 1.4x as fast on a CPU, but its numbers differ from leaves by float "
                        "rounding, so a run is not the same run (docs/training.md, 'Speed notes'); default: "
                        "as the plan says (leaves in the shipped plans)")
