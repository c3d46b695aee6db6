"""Runs of a plan as one process per seed against one vmapped process per run (``reproduce --vmap-seeds``).

Runs ``motorsynergy reproduce PLAN --scale S --only RUN ... --jobs N`` into two fresh results folders, once
with a process per seed (the default on a CPU) and once with ``--vmap-seeds`` (each run's seeds stacked
and ``jax.vmap``-ed in one process), alternating ``--rounds`` times, and reports for each: the wall time
and the CPU time of the whole command (its workers included), the job phase (first job started to last
job ended, from the jobs' status files), and each seed's final evaluation return (the two ways agree only
up to float rounding, which a chaotic training run then amplifies: docs/training.md, "Many seeds")::

    .venv/bin/python benchmarks/bench_vmapped_jobs.py paper1 quick --only HC HC-TD3 --jobs 2 --out FILE.json
"""

from __future__ import annotations

import argparse
import csv
import json
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_plan_wall import job_phase  # first job started to last job ended, from the status files


def final_returns(experiment: Path) -> dict[str, float]:
    """``<env>/<algo>/seed-<k>`` -> the last epoch's mean evaluation return (progress.csv)."""
    out = {}
    for path in sorted(experiment.glob("*/*/seed-*/progress.csv")):
        with path.open() as handle:
            rows = list(csv.DictReader(handle))
        column = "eval/return_mean"
        out["/".join(path.parts[-4:-1])] = float(rows[-1][column])
    return out


def run_once(args: argparse.Namespace, vmapped: bool, results: Path) -> dict[str, object]:
    argv = [sys.executable, "-m", "motorsynergy", "reproduce", args.plan, "--scale", args.scale, "--jobs",
            str(args.jobs), "--results", str(results), "--only", *args.only,
            "--vmap-seeds" if vmapped else "--no-vmap-seeds"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"reproduce failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    experiment = results / f"{args.plan}-{args.scale}"
    return {"vmapped": vmapped, "wall_s": wall, "cpu_s": (after.ru_utime - before.ru_utime)
            + (after.ru_stime - before.ru_stime), "job_phase_s": job_phase(experiment)[0],
            "final_returns": final_returns(experiment)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("plan")
    parser.add_argument("scale")
    parser.add_argument("--only", nargs="+", required=True, help="the plan's runs to train")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    rows = []
    for r in range(args.rounds):
        for vmapped in ((False, True) if r % 2 == 0 else (True, False)):  # the order alternates by round
            results = Path(tempfile.mkdtemp(prefix="vmapped-jobs-"))
            try:
                row = {"round": r, **run_once(args, vmapped, results)}
            finally:
                shutil.rmtree(results, ignore_errors=True)
            rows.append(row)
            print(json.dumps(row), flush=True)
    out = {"plan": args.plan, "scale": args.scale, "only": args.only, "jobs": args.jobs, "rows": rows,
           "machine": platform.processor() or platform.machine()}
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
