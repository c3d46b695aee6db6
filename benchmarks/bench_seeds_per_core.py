"""Several seeds per process on one core: does stacking them in one vmapped call raise a core's share of its
arithmetic ceiling?

A single seed at 64x64 spends most of its learning call on the call's fixed cost (docs/benchmarks.md,
section 10); N seeds stacked on a leading axis and ``jax.vmap``-ed share that cost in one call. This measures
it in one process, on one core (run it under ``taskset -c N``), the contenders built once and then
**interleaved** in ``--rounds`` rounds (this VM's speed drifts by up to 1.5x within minutes, so only rounds
that alternate compare):

* each contender: ``count`` seeds, held as the shipped single-seed path for 1 (``loop``), else ``vmap`` (and
  ``loop`` too with ``--modes vmap loop``: the per-seed calls of one process);
* per round: ``--steps`` env steps per seed of each contender's training loop (env steps, buffer, learning
  call), each bracketed by the single-thread float32 matmul ceiling (a jitted 1024^3 product) just before
  and just after it;
* **share** = XLA's flop count of one seed's update x total env-steps/s / the higher of its two ceilings
  (``share_of_top_ceiling``: / the highest ceiling of the whole run, the stricter figure).

Run from the repository root (XLA single-threaded, as the jobs run)::

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        taskset -c 1 .venv/bin/python benchmarks/bench_seeds_per_core.py --hidden 64 --counts 1 3 8
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import jax
import numpy as np

from motorsynergy.rl import SACConfig, TrainConfig, Trainer

ROOT = Path(__file__).resolve().parents[1]


def matmul_ceiling(n: int = 1024, repeats: int = 5) -> float:
    """Single-thread float32 GFLOP/s of one jitted n x n x n product (best of three timings)."""
    a = jax.numpy.asarray(np.random.default_rng(0).normal(size=(n, n)).astype(np.float32))
    f = jax.jit(lambda x: x @ x)
    f(a).block_until_ready()
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(repeats):
            f(a).block_until_ready()
        best = min(best, time.perf_counter() - start)
    return 2 * n**3 * repeats / best / 1e9


def build(hidden: int, batch: int, count: int, mode: str, env_id: str, tmp: str) -> tuple[Trainer, float]:
    """A warmed-up, compiled trainer of ``count`` seeds and the flops of one seed's learning call."""
    trainer = Trainer(TrainConfig(env_id=env_id, algo="sac", algo_config=SACConfig(hidden=(hidden, hidden)),
                                  seeds=tuple(range(1, count + 1)), seed_batching=mode, epochs=1,
                                  epoch_length=1000, warmup_steps=1000, batch_size=batch, eval_episodes=0,
                                  results=tmp))
    trainer.collector.warmup(1000)
    trainer.collector.learn(100, trainer.seed_batch)  # compile
    seeds = trainer.seed_batch
    batch_np = trainer.buffer.sample(trainer.rngs, batch)
    obs = np.zeros((count, trainer.spec.obs_dim), np.float32)
    if isinstance(seeds.state, list):  # per-seed calls: one seed's
        lowered = seeds.step_fn.lower(seeds.state[0], batch_np[0], obs[0])
        flops = float(lowered.compile().cost_analysis()["flops"])
    else:  # one call for all seeds
        lowered = seeds.step_fn.lower(seeds.state, batch_np, obs)
        flops = float(lowered.compile().cost_analysis()["flops"]) / count
    return trainer, flops


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--batch", type=int, default=None, help="default 128 at 64 wide or less, else 256")
    p.add_argument("--counts", type=int, nargs="+", default=[1, 3, 8], help="seeds per process")
    p.add_argument("--modes", nargs="+", choices=("vmap", "loop"), default=["vmap"],
                   help="how counts above 1 hold their seeds")
    p.add_argument("--steps", type=int, default=400, help="env steps per seed of each contender per round")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--env", default="HalfCheetah-Energy0-v0")
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "seeds_per_core.json"))
    args = p.parse_args()
    batch = args.batch or (128 if args.hidden <= 64 else 256)
    started, cpu_started = time.perf_counter(), time.process_time()
    contenders: dict[str, tuple[Trainer, float, int]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for count in args.counts:
            for mode in (["loop"] if count == 1 else args.modes):
                trainer, flops = build(args.hidden, batch, count, mode, args.env, tmp)
                contenders[f"{count} {mode}"] = (trainer, flops, count)
        rounds = []
        for r in range(args.rounds):
            row: dict[str, object] = {"round": r}
            after = matmul_ceiling()
            for name, (trainer, flops, count) in contenders.items():
                before = after
                wall, cpu = time.perf_counter(), time.process_time()
                trainer.collector.learn(args.steps, trainer.seed_batch)
                wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
                after = matmul_ceiling()
                ceiling = max(before, after)  # the higher of the two: a share not flattered by a slow ceiling
                rate = count * args.steps / wall
                row[name] = {"steps_per_s": rate, "cpu_per_wall": cpu / wall, "ceiling_gflops": [before, after],
                             "share_of_ceiling": flops * rate / (ceiling * 1e9)}
            rounds.append(row)
            print(json.dumps(row), flush=True)
    # the highest ceiling seen in the whole run: what the core can do when nothing else holds it back
    top = max(c for row in rounds for name in contenders for c in row[name]["ceiling_gflops"])
    for row in rounds:
        for name, (_, flops, _) in contenders.items():
            row[name]["share_of_top_ceiling"] = flops * row[name]["steps_per_s"] / (top * 1e9)
    best = {name: max(rounds, key=lambda row, n=name: row[n]["share_of_ceiling"])[name] for name in contenders}
    paired = {name: [row[name]["steps_per_s"] / row["1 loop"]["steps_per_s"] for row in rounds]
              for name in contenders if "1 loop" in contenders}
    out = {"hidden": args.hidden, "batch": batch, "steps": args.steps, "rounds": rounds, "best": best,
           "top_ceiling_gflops": top,
           "speed_vs_one_seed_per_round": paired,
           "flops_per_seed_step": {name: c[1] for name, c in contenders.items()},
           "wall_s": time.perf_counter() - started, "cpu_s": time.process_time() - cpu_started,
           "machine": platform.processor() or platform.machine(), "jax": jax.__version__,
           "backend": jax.default_backend()}
    print(json.dumps({"best": best, "speed_vs_one_seed_per_round": paired, "wall_s": out["wall_s"],
                      "cpu_s": out["cpu_s"]}))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
