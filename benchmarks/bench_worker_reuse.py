"""What a job costs beyond its own work when every job gets a fresh process, against one worker process that
runs job after job (``python -m motorsynergy.experiments.worker --serve``, the local executor's default).

A short plan of quick-shaped jobs (HalfCheetah SAC, 64x64, batch 128, one evaluation episode, 10 x 1000-step
rollouts at each of its checkpoints; ``--epochs`` epochs of 1000 steps, ``--seeds`` seeds) runs through the local
executor with ``--jobs 1``, once with reuse and once with a process per job, in alternating order for
``--rounds`` rounds (robust to the machine's slow drifts), each into a fresh results folder. Reported per mode:
the jobs' seconds (the executor's own clock, from handing the job out to its end), the first job apart (a
reused worker's first job pays the process start like any fresh one), the wall time and the CPU time of the
worker processes, and whether the two modes' rollouts and synergy tables are the same bytes.
Run it on one core::

    taskset -c 1 .venv/bin/python benchmarks/bench_worker_reuse.py --out benchmarks/out/worker_reuse.json
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

from motorsynergy.experiments.cost import cpu_model
from motorsynergy.experiments.executors.local import run_local
from motorsynergy.experiments.overview import Overview
from motorsynergy.experiments.plan_file import load_plan

PLAN = """[plan]
name = "reuse"

[defaults]
algo = "sac"
epoch_length = 1000

[scales.quick]
seeds = {seeds}
epochs = {epochs}
checkpoint_every = {every}
batch_size = 128
eval_episodes = 1
algo_config = {{ hidden = [64, 64] }}

[[runs]]
name = "HC"
env_id = "HalfCheetah-Energy0-v0"
"""


def outputs_digest(experiment: Path) -> str:
    """One hash of every run's rollouts and synergy table (the numbers a job produces)."""
    digest = hashlib.sha256()
    runs = "*/*/seed-*"
    for path in sorted(experiment.glob(f"{runs}/rollouts/*.npz")) + sorted(experiment.glob(f"{runs}/synergy.csv")):
        digest.update(path.relative_to(experiment).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def one_round(plan_path: Path, reuse: bool, folder: Path) -> dict:
    plan = load_plan(plan_path)
    jobs = plan.jobs("quick", folder)
    experiment = folder / plan.experiment("quick")
    view = Overview("reuse", jobs, 1, io.StringIO(), every=1e9, tty=False)
    wall, before = time.perf_counter(), os.times()
    results = run_local(plan, jobs, folder, experiment, 1, view, poll=1.0, reuse=reuse)
    after = os.times()
    if not all(r.ok for r in results):
        raise SystemExit(f"a job failed: {[r.error for r in results if not r.ok]}")
    return {"job_s": [r.seconds for r in results], "wall_s": time.perf_counter() - wall,
            "cpu_s": (after.children_user + after.children_system - before.children_user - before.children_system),
            "digest": outputs_digest(experiment)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--epochs", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    rounds: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        plan_path = Path(tmp) / "plan.toml"
        plan_path.write_text(PLAN.format(seeds=list(range(1, args.seeds + 1)), epochs=args.epochs,
                                         every=max(1, args.epochs // 2)))
        for r in range(args.rounds):
            order = (True, False) if r % 2 == 0 else (False, True)
            for reuse in order:
                folder = Path(tmp) / f"round-{r}-{'reuse' if reuse else 'fresh'}"
                result = one_round(plan_path, reuse, folder)
                rounds.append({"round": r, "reuse": reuse, **result})
                print(f"round {r} {'reuse' if reuse else 'fresh'}: jobs "
                      f"{' '.join(f'{s:.1f}' for s in result['job_s'])} s; wall {result['wall_s']:.1f} s, "
                      f"CPU {result['cpu_s']:.1f} s", flush=True)
    summary = {}
    for reuse in (True, False):
        mine = [x for x in rounds if x["reuse"] == reuse]
        later = [s for x in mine for s in x["job_s"][1:]]
        summary["reuse" if reuse else "fresh"] = {
            "first_job_s_median": statistics.median(x["job_s"][0] for x in mine),
            "later_jobs_s_median": statistics.median(later),
            "wall_s": [x["wall_s"] for x in mine], "cpu_s": [x["cpu_s"] for x in mine]}
    paired = [b["wall_s"] / a["wall_s"] for a in rounds if a["reuse"] for b in rounds
              if not b["reuse"] and b["round"] == a["round"]]
    out = {"machine": cpu_model() or platform.processor(), "cpus": os.cpu_count(),
           "date": time.strftime("%Y-%m-%d"),
           "seeds": args.seeds, "epochs": args.epochs, "rounds": rounds, "summary": summary,
           "fresh_over_reuse_wall": paired,
           "same_outputs": len({x["digest"] for x in rounds}) == 1}
    print(json.dumps({k: v for k, v in out.items() if k != "rounds"}, indent=1))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
