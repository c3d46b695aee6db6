"""Why small networks cannot reach the arithmetic ceiling on XLA's CPU runtime: the learning call's fixed cost.

In one process on one core (run it under ``taskset -c N``, XLA single-threaded), SAC on HalfCheetah-Energy0-v0:

* the jitted learning call (one SAC update and the next action) on a fixed batch, for several batch
  sizes at each width; a least-squares line ``t(B) = t0 + B * t1`` splits it into the **fixed cost**
  ``t0`` (per-op and per-buffer work that does not grow with the batch) and the **per-row cost** ``t1``;
* ``dispatch``: a jitted call that takes and returns the same learner state (donated) and does nothing:
  the cost of passing the state in and out alone;
* the matmul ceiling of the same process (a jitted 1024^3 float32 product) and XLA's flop count of
  each call, hence the share of the ceiling the call alone reaches at each batch, and the share it
  would reach with the fixed cost gone (``flops / (B t1) / ceiling``).

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        taskset -c 1 .venv/bin/python benchmarks/bench_call_floor.py --out benchmarks/out/call_floor.json
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import jax
import numpy as np

from motorsynergy.experiments.cost import cpu_model
from motorsynergy.rl import SACConfig, TrainConfig, Trainer

ROOT = Path(__file__).resolve().parents[1]


def best_seconds(fn, calls: int, rounds: int = 3) -> float:
    """Seconds per call of ``fn`` (synchronised), the best of ``rounds``."""
    best = np.inf
    for _ in range(rounds):
        started = time.perf_counter()
        for _ in range(calls):
            out = fn()
        jax.block_until_ready(out)
        best = min(best, (time.perf_counter() - started) / calls)
    return best


def matmul_ceiling(n: int = 1024) -> float:
    a = jax.numpy.asarray(np.random.default_rng(0).normal(size=(n, n)).astype(np.float32))
    f = jax.jit(lambda x: x @ x)
    f(a).block_until_ready()
    return 2 * n**3 / best_seconds(lambda: f(a), 5) / 1e9


def measure_batch(hidden: int, batch: int, env_id: str) -> tuple[dict, object]:
    """The learning call's time and flops at one width and batch, and the learner state."""
    trainer = Trainer(TrainConfig(env_id=env_id, algo="sac", algo_config=SACConfig(hidden=(hidden, hidden)),
                                  epochs=1, epoch_length=100, warmup_steps=600, batch_size=batch,
                                  eval_episodes=0, checkpoint_every=10, results=tempfile.mkdtemp()))
    trainer.collector.warmup(600)
    seeds = trainer.seed_batch
    sample = trainer.buffer.sample(trainer.rngs, batch)
    obs = np.zeros((1, trainer.spec.obs_dim), np.float32)
    flops = float(seeds.step_fn.lower(seeds.state[0], sample[0], obs[0])
                  .compile().cost_analysis()["flops"])

    def call():
        seeds.learn(sample, obs)
        return seeds.state

    for _ in range(5):
        call()
    seconds = best_seconds(call, max(20, int(2e5 / (hidden * batch))))
    return {"batch": batch, "flops": flops, "call_us": seconds * 1e6}, seeds.state[0]


def dispatch_cost(state) -> float:
    """µs of a jitted call that takes the learner state (donated) and returns it unchanged."""
    noop = jax.jit(lambda s: s, donate_argnums=0)
    holder = [noop(jax.tree_util.tree_map(lambda x: x.copy(), state))]

    def step():
        holder[0] = noop(holder[0])
        return holder[0]

    step()
    return best_seconds(step, 500) * 1e6


def measure_width(hidden: int, batches: list[int], env_id: str) -> dict:
    rows, state = [], None
    for batch in batches:
        row, state = measure_batch(hidden, batch, env_id)
        rows.append(row)
    b = np.array([r["batch"] for r in rows], float)
    t = np.array([r["call_us"] for r in rows])
    slope, intercept = np.polyfit(b, t, 1)
    return {"hidden": hidden, "rows": rows, "fixed_us": float(intercept), "per_row_us": float(slope),
            "dispatch_us": dispatch_cost(state), "leaves": len(jax.tree_util.tree_leaves(state))}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--widths", type=int, nargs="+", default=[64, 256])
    p.add_argument("--batches", type=int, nargs="+", default=[8, 32, 128, 256, 512])
    p.add_argument("--env", default="HalfCheetah-Energy0-v0")
    p.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "out" / "call_floor.json")
    args = p.parse_args()
    wall, cpu = time.perf_counter(), time.process_time()
    ceiling = matmul_ceiling()
    out = {"machine": cpu_model(), "jax": jax.__version__,
           "date": time.strftime("%Y-%m-%d"), "ceiling_gflops": ceiling, "widths": []}
    for hidden in args.widths:
        width = measure_width(hidden, args.batches, args.env)
        for row in width["rows"]:
            row["share_of_ceiling"] = row["flops"] / (row["call_us"] * 1e-6) / (ceiling * 1e9)
            marginal = row["batch"] * width["per_row_us"] * 1e-6
            row["share_without_fixed_cost"] = row["flops"] / marginal / (ceiling * 1e9)
        out["widths"].append(width)
        print(json.dumps(width), flush=True)
    out["ceiling_after_gflops"] = matmul_ceiling()  # the VM's speed drifts: the ceiling at both ends
    out["wall_s"], out["cpu_s"] = time.perf_counter() - wall, time.process_time() - cpu
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps({k: v for k, v in out.items() if k != "widths"}))


if __name__ == "__main__":
    main()
