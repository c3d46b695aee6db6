"""Several seeds in one process on the CPU: per-seed loop vs ``jax.vmap`` (HalfCheetah-v5 SAC, reference sizes).

Prints total env-steps/s (all seeds together) of each mode, alternating ``--repeats`` times::

    PYTHONPATH=src python benchmarks/bench_rl_seeds.py --seeds 2 --steps 300
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time

from motorsynergy.rl import TrainConfig, Trainer


def make(mode: str, n_seeds: int, tmp: str) -> Trainer:
    trainer = Trainer(TrainConfig(env_id="HalfCheetah-v5", seeds=tuple(range(1, n_seeds + 1)), epochs=1,
                                  epoch_length=1000, eval_episodes=0, seed_batching=mode, results=tmp))
    trainer.collector.warmup(1000)
    trainer.collector.learn(100, trainer.seed_batch)  # compile
    return trainer


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--repeats", type=int, default=2)
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        trainers = {mode: make(mode, args.seeds, tmp) for mode in ("loop", "vmap")}
        rates: dict[str, list[float]] = {m: [] for m in trainers}
        for _ in range(args.repeats):
            for mode, trainer in trainers.items():
                t0 = time.perf_counter()
                trainer.collector.learn(args.steps, trainer.seed_batch)
                rates[mode].append(args.seeds * args.steps / (time.perf_counter() - t0))
                print(mode, f"{rates[mode][-1]:.1f} total steps/s", flush=True)
    print(json.dumps({m: statistics.median(v) for m, v in rates.items()}))


if __name__ == "__main__":
    main()
