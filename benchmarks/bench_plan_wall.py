"""A plan's measured wall time against ``plan``'s estimate and against its jobs' summed training time.

Runs ``reproduce PLAN --scale S --jobs N`` into a fresh results folder (or only reads one that such a
run left, with ``--read``) and reports, for the job phase (first job started to last job ended, from the
jobs' status files):

* **estimate**: ``plan --jobs N``'s estimate from this machine's cached speeds (its own number: job
  seconds / N, scaled by what an earlier ``reproduce``'s jobs took where it recorded that), and the
  unscaled one from the speed measurement alone;
* **training time**: each job's training stage, the last ``wall_time_s`` of its ``progress.csv``
  (training with its per-epoch evaluation), summed over the jobs and divided by N; the issue's target
  is wall <= 1.2 x this (start-up, compilation, collection, analysis and idle workers at the end are
  the rest);
* wall and CPU time of the whole command (the workers' CPU included), its wall over the same training
  time (the plan's finish, summary, report, figures and claims, counted too), and the machine.

With ``--vmap-seeds`` the plan runs as ``reproduce --vmap-seeds`` runs it (one process per run, its seeds
stacked and vmapped), the estimate is ``plan --vmap-seeds``'s, and a job's training time is its process's
(the longest of its seeds' ``progress.csv``, which all count the same clock), not the sum over its seeds.

    .venv/bin/python benchmarks/bench_plan_wall.py paper1 quick --jobs 2 --results /tmp/p1q --out FILE.json
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from motorsynergy.experiments.cost import cpu_model, plan_costs, plan_job_seconds
from motorsynergy.experiments.executors.local import reuses_workers
from motorsynergy.experiments.plan_file import load_plan
from motorsynergy.rl.common.config import LEARNER_STATES


def job_phase(experiment: Path) -> tuple[float, int]:
    """Seconds from the first job's start to the last job's end, and the number of jobs, from the status files."""
    statuses = [json.loads(p.read_text()) for p in sorted((experiment / "jobs").glob("*.json"))]
    if not statuses or any(s.get("state") != "done" for s in statuses):
        raise SystemExit(f"{experiment}: not every job is done; run reproduce to the end first")
    return max(s["updated"] for s in statuses) - min(s["started"] for s in statuses), len(statuses)


def training_seconds(experiment: Path, vmapped: bool = False) -> list[float]:
    """Each job's training stage (epochs with their evaluation), from its progress.csv: one per seed, or
    with ``vmapped`` one per run (``<env>/<algo>``), the longest of its seeds, which trained in one process."""
    by_job: dict[str, float] = {}
    for path in sorted(experiment.glob("*/*/seed-*/progress.csv")):
        with path.open() as handle:
            rows = list(csv.DictReader(handle))
        job = "/".join(path.parts[-4:-2]) if vmapped else "/".join(path.parts[-4:-1])
        by_job[job] = max(by_job.get(job, 0.0), float(rows[-1]["wall_time_s"]))
    return list(by_job.values())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("plan")
    parser.add_argument("scale")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--results", type=Path, required=True)
    parser.add_argument("--read", action="store_true", help="only read a finished run in --results")
    parser.add_argument("--vmap-seeds", action="store_true", help="run and cost it as reproduce --vmap-seeds")
    parser.add_argument("--learner-state", choices=LEARNER_STATES, default=None,
                        help="run and cost it as reproduce --learner-state")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    plan = load_plan(args.plan)
    # what `plan --jobs N` prints now: scaled by earlier runs' jobs where recorded, and the raw measurement
    costs = plan_costs(plan, args.scale, args.results, measure=False, workers=args.jobs,
                       vmap_seeds=args.vmap_seeds, learner_state=args.learner_state)
    raw = plan_costs(plan, args.scale, args.results, measure=False, vmap_seeds=args.vmap_seeds,
                     learner_state=args.learner_state)
    if any(c.seconds is None for c in costs):
        raise SystemExit("no cached speed for some jobs: run `motorsynergy plan` for this plan once first")
    # as `plan` sums them: the local workers run job after job, a fresh process's start once per worker
    estimate = plan_job_seconds(costs, args.jobs, reused=reuses_workers()) / args.jobs
    out: dict = {"plan": args.plan, "scale": args.scale, "jobs": args.jobs, "vmap_seeds": args.vmap_seeds,
                 "learner_state": args.learner_state,
                 "date": time.strftime("%Y-%m-%d"),
                 "machine": cpu_model(), "cpus": os.cpu_count(),
                 "estimate_s": estimate, "reused_workers": reuses_workers(),
                 "unscaled_estimate_s": plan_job_seconds(raw, args.jobs, reused=reuses_workers()) / args.jobs}
    if not args.read:
        wall, before = time.perf_counter(), os.times()
        subprocess.run([sys.executable, "-m", "motorsynergy", "reproduce", args.plan, "--scale", args.scale,
                        "--jobs", str(args.jobs), "--results", str(args.results),
                        "--vmap-seeds" if args.vmap_seeds else "--no-vmap-seeds",
                        *(["--learner-state", args.learner_state] if args.learner_state else [])], check=True)
        after = os.times()
        out["command_wall_s"] = time.perf_counter() - wall
        out["command_cpu_s"] = (after.children_user + after.children_system
                                - before.children_user - before.children_system)
    experiment = args.results / plan.experiment(args.scale)
    out["job_phase_wall_s"], out["n_jobs"] = job_phase(experiment)
    training = training_seconds(experiment, args.vmap_seeds)
    out["training_s_per_worker"] = sum(training) / args.jobs
    out["wall_over_estimate"] = out["job_phase_wall_s"] / estimate
    out["wall_over_training"] = out["job_phase_wall_s"] / out["training_s_per_worker"]
    if "command_wall_s" in out:  # the plan's whole wall time, its finish (summary, report, claims) included
        out["command_over_training"] = out["command_wall_s"] / out["training_s_per_worker"]
    print(json.dumps(out, indent=1))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
