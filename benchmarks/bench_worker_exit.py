"""How long a job process takes to end after its last output, with Python's normal exit and with ``os._exit``.

A plan's worker (``python -m motorsynergy.experiments.worker``) ends once its status file says "done"; until the
process is gone its core cannot start the next job. This runs a small training (HalfCheetah-Energy0-v0, SAC
64x64, 300 steps, one evaluation episode) in a fresh process, which prints the time of its last output and then
exits normally or with ``os._exit``; the parent measures from that time to the process's end. ``--rounds``
pairs, alternating which goes first; one core (``taskset``), XLA single-threaded::

    taskset -c 1 .venv/bin/python benchmarks/bench_worker_exit.py --rounds 5
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

CHILD = """
import os, sys, tempfile, time
from motorsynergy.rollouts.dispatch import prefer_single_threaded_xla, use_compilation_cache
prefer_single_threaded_xla(); use_compilation_cache()
from motorsynergy.rl import SACConfig, TrainConfig, Trainer
Trainer(TrainConfig(env_id="HalfCheetah-Energy0-v0", algo="sac", algo_config=SACConfig(hidden=(64, 64)), epochs=1,
                    epoch_length=300, warmup_steps=200, batch_size=128, eval_episodes=1, checkpoint_every=1,
                    results=tempfile.mkdtemp())).run()
print(time.time(), flush=True)
if sys.argv[1] == "os._exit":
    os._exit(0)
"""


def teardown(mode: str) -> float:
    """Seconds from the child's last output to its end."""
    out = subprocess.run([sys.executable, "-c", CHILD, mode], capture_output=True, text=True, check=True)
    return time.time() - float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    wall, cpu = time.perf_counter(), time.process_time()
    seen: dict[str, list[float]] = {"normal exit": [], "os._exit": []}
    for index in range(args.rounds):
        modes = list(seen) if index % 2 == 0 else list(seen)[::-1]
        for mode in modes:
            seen[mode].append(teardown(mode))
    result = {mode: {"median_s": statistics.median(v), "all_s": v} for mode, v in seen.items()}
    result.update(wall_s=time.perf_counter() - wall, children_cpu_s=None)
    for mode, v in seen.items():
        print(f"{mode:12s} median {statistics.median(v):.3f} s  (each: {', '.join(f'{x:.3f}' for x in v)})")
    import resource

    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    result["children_cpu_s"] = children.ru_utime + children.ru_stime
    print(f"benchmark: {result['wall_s']:.0f} s wall, {result['children_cpu_s']:.0f} s CPU of its children "
          f"({time.process_time() - cpu:.1f} s its own)")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
