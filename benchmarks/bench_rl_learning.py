"""Learning benchmark: HalfCheetah-v5 SAC, 3 seeds, deterministic eval return vs env steps, ours vs SB3.

Launch (each in the background, ``nice -n 10``; they take hours on a shared 2-core machine)::

    PYTHONPATH=src python -m motorsynergy train --env HalfCheetah-v5 --algo sac --seeds 1 2 3 --epochs 300 \\
        --checkpoint-every 25 --results benchmarks/out/learn --name hc_sac --no-progress
    for s in 1 2 3; do benchmarks/.venv-sb3/bin/python benchmarks/sb3_worker.py learn --seed $s \\
        --steps 100000 --out benchmarks/out/sb3_learn_seed$s.csv & done

Both use the reference hyper-parameters and 3 deterministic eval episodes (ours after every epoch of 1000
steps, SB3 every 10,000 steps). Then summarise at the env-step counts both reached::

    python benchmarks/bench_rl_learning.py
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent / "out"


def _read(path: Path, step_key: str, ret_key: str) -> dict[int, float]:
    if not path.is_file():
        return {}
    with open(path, newline="") as f:
        return {int(float(r[step_key])): float(r[ret_key]) for r in csv.DictReader(f)}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--ours", default=str(OUT / "learn" / "hc_sac" / "HalfCheetah-v5" / "sac"))
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    args = p.parse_args()
    ours = {s: _read(Path(args.ours) / f"seed-{s}" / "progress.csv", "env_steps", "eval/return_mean")
            for s in args.seeds}
    sb3 = {s: _read(OUT / f"sb3_learn_seed{s}.csv", "env_steps", "eval_return_mean") for s in args.seeds}
    print("| env steps | ours: mean (per seed) | SB3: mean (per seed) |")
    print("|---|---|---|")
    for step in range(10_000, 300_001, 10_000):
        a = [ours[s][step] for s in args.seeds if step in ours[s]]
        b = [sb3[s][step] for s in args.seeds if step in sb3[s]]
        if not a and not b:
            continue
        fmt = lambda v: f"{np.mean(v):.0f} ({', '.join(f'{x:.0f}' for x in v)})" if v else "–"  # noqa: E731
        print(f"| {step:,} | {fmt(a)} | {fmt(b)} |")
    last = {s: max(ours[s]) if ours[s] else 0 for s in args.seeds}
    print("\nours: last epoch reached per seed (env steps):", last)
    print("SB3: last eval per seed (env steps):", {s: max(sb3[s]) if sb3[s] else 0 for s in args.seeds})


if __name__ == "__main__":
    main()
