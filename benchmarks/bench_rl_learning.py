"""Learning benchmark: HalfCheetah-v5 SAC, 3 seeds, deterministic eval return vs env steps, ours vs SB3.

Launch (each in the background; one process per core, ``taskset`` keeps them apart)::

    PYTHONPATH=src python -m motorsynergy train --env HalfCheetah-v5 --algo sac --seeds 1 2 3 --epochs 100 \\
        --checkpoint-every 25 --results benchmarks/out/learn --name hc_sac --no-progress
    PYTHONPATH=src python -m motorsynergy train --env HalfCheetah-v5 --algo sac --seeds 1 2 3 --epochs 100 \\
        --checkpoint-every 25 --matmul-dtype bfloat16 --results benchmarks/out/learn --name hc_sac_bf16 \\
        --no-progress
    for s in 1 2 3; do benchmarks/.venv-sb3/bin/python benchmarks/sb3_worker.py learn --seed $s \\
        --steps 100000 --out benchmarks/out/sb3_learn_seed$s.csv; done

Both use the reference hyper-parameters and 3 deterministic eval episodes (ours after every epoch of 1000
steps, SB3 every 10,000 steps). Then summarise at the env-step counts reached::

    python benchmarks/bench_rl_learning.py

The last line compares each of our configurations with SB3 at ``--at`` steps: the difference of the means
and its 95 % Welch interval (with 3 seeds a side, only a large gap is distinguishable from seed noise).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np
from scipy import stats

OUT = Path(__file__).resolve().parent / "out"
OURS = {"ours float32": OUT / "learn" / "hc_sac" / "HalfCheetah-v5" / "sac",
        "ours bfloat16": OUT / "learn" / "hc_sac_bf16" / "HalfCheetah-v5" / "sac"}


def _read(path: Path, step_key: str, ret_key: str) -> dict[int, float]:
    if not path.is_file():
        return {}
    with open(path, newline="") as f:
        return {int(float(r[step_key])): float(r[ret_key]) for r in csv.DictReader(f)}


def _welch(a: list[float], b: list[float]) -> str:
    """Difference of means a − b with its 95 % Welch–Satterthwaite interval."""
    va, vb = np.var(a, ddof=1) / len(a), np.var(b, ddof=1) / len(b)
    dof = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    half = stats.t.ppf(0.975, dof) * np.sqrt(va + vb)
    diff = np.mean(a) - np.mean(b)
    return f"{diff:+.0f} (95 % CI {diff - half:+.0f} … {diff + half:+.0f})"


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--at", type=int, default=100_000, help="env steps of the final comparison")
    args = p.parse_args()
    curves = {name: {s: _read(root / f"seed-{s}" / "progress.csv", "env_steps", "eval/return_mean")
                     for s in args.seeds} for name, root in OURS.items()}
    curves["SB3"] = {s: _read(OUT / f"sb3_learn_seed{s}.csv", "env_steps", "eval_return_mean") for s in args.seeds}
    curves = {k: v for k, v in curves.items() if any(v.values())}
    names = list(curves)
    print("| env steps | " + " | ".join(f"{n}: mean (per seed)" for n in names) + " |")
    print("|---|" + "---|" * len(names))

    def at(name: str, step: int) -> list[float]:
        return [curves[name][s][step] for s in args.seeds if step in curves[name][s]]

    for step in range(10_000, 1_000_001, 10_000):
        cols = [at(n, step) for n in names]
        if not any(cols):
            continue
        fmt = lambda v: f"{np.mean(v):.0f} ({', '.join(f'{x:.0f}' for x in v)})" if v else "–"  # noqa: E731
        print(f"| {step:,} | " + " | ".join(fmt(c) for c in cols) + " |")
    for name in names:
        print(f"{name}: last env step per seed", {s: max(c) if c else 0 for s, c in curves[name].items()})
    if "SB3" in curves:
        for name in names[:-1]:
            a, b = at(name, args.at), at("SB3", args.at)
            if len(a) > 1 and len(b) > 1:
                print(f"{name} − SB3 at {args.at:,} steps: {_welch(a, b)}")


if __name__ == "__main__":
    main()
