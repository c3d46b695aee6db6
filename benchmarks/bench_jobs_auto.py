"""``--jobs auto``'s measurement on this machine: aggregate env-steps/s of n training processes side by side.

For a plan and scale, ``n = 1 .. usable cores`` processes of the plan's first learner shape start together
(:func:`motorsynergy.experiments.concurrency.measure_concurrency`, the same measurement ``--jobs auto`` caches);
prints each n's aggregate rate, the speed-up over one process and the choice (the fewest jobs within 5 % of
the fastest), with the wall and CPU time of the whole measurement (the children's CPU included).

    .venv/bin/python benchmarks/bench_jobs_auto.py paper1 quick decisive --out FILE.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

from motorsynergy.experiments.concurrency import measure_concurrency
from motorsynergy.experiments.plan_file import load_plan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("plan")
    parser.add_argument("scales", nargs="+")
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    plan = load_plan(args.plan)
    out: dict = {"machine": platform.processor() or platform.machine(), "date": time.strftime("%Y-%m-%d"),
                 "cpus": os.cpu_count(), "steps": args.steps}
    for scale in args.scales:
        job = plan.jobs(scale, "results")[0]
        wall, cpu = time.perf_counter(), os.times()
        result = measure_concurrency(plan, job, steps=args.steps)
        after = os.times()
        result["wall_s"] = time.perf_counter() - wall
        result["cpu_s"] = (after.user + after.system + after.children_user + after.children_system
                           - cpu.user - cpu.system - cpu.children_user - cpu.children_system)
        hidden = job.config.train.algo_config.hidden if job.config.train.algo_config else "default"
        out[scale] = {"job": job.label, "hidden": list(hidden) if hidden != "default" else hidden, **result}
        one = result["rates"]["1"]
        rates = ", ".join(f"{n} jobs {r:.0f} ({r / one:.2f}x)" for n, r in result["rates"].items())
        print(f"{args.plan} {scale} ({job.label}, hidden {hidden}): env-steps/s {rates}; choice: {result['best']} "
              f"job(s); measured in {result['wall_s']:.0f} s wall, {result['cpu_s']:.0f} s CPU", flush=True)
    if args.out:
        args.out.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
