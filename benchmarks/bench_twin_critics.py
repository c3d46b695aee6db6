"""Could the two critics run as one batched product? The critic loss's value and gradient, both ways.

SAC's twin critics ``Q1``, ``Q2`` are two MLPs on the same input (``TwinQ``): two 64x64 (or 256x256) products
per layer, each small for XLA's CPU kernels (docs/benchmarks.md, section 10). Stacking their parameters and
mapping one MLP over the stack (``jax.vmap``) makes each layer one batched product of twice the work. Timed
here, in one process, on a fixed batch (the jitted ``value_and_grad`` of the critic loss, best of three rounds
of ``--repeats`` calls, the two interleaved), with whether the two give the same numbers bit for bit::

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        taskset -c 1 .venv/bin/python benchmarks/bench_twin_critics.py
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.rl.common.networks import TwinQ


def _mlp(params: dict, x: jax.Array) -> jax.Array:
    """One critic from its ``Dense_i`` parameters: ReLU hidden layers, a linear output."""
    n = len(params)
    for i in range(n):
        layer = params[f"Dense_{i}"]
        x = x @ layer["kernel"] + layer["bias"]
        if i < n - 1:
            x = jax.nn.relu(x)
    return x[..., 0]


def measure(width: int, batch: int, repeats: int, obs_dim: int = 17, act_dim: int = 6) -> dict[str, object]:
    critic = TwinQ((width, width))
    rng = np.random.default_rng(0)
    obs = jnp.asarray(rng.normal(size=(batch, obs_dim)), jnp.float32)
    act = jnp.asarray(rng.uniform(-1, 1, size=(batch, act_dim)), jnp.float32)
    target = jnp.asarray(rng.normal(size=(batch,)), jnp.float32)
    params = critic.init(jax.random.PRNGKey(0), obs, act)

    def two_products(p: dict) -> jax.Array:
        q1, q2 = critic.apply(p, obs, act)
        return 0.5 * jnp.mean((q1 - target) ** 2) + 0.5 * jnp.mean((q2 - target) ** 2)

    def one_batched(p: dict) -> jax.Array:
        stacked = jax.tree_util.tree_map(lambda a, b: jnp.stack([a, b]), p["params"]["q1"], p["params"]["q2"])
        q = jax.vmap(_mlp, in_axes=(0, None))(stacked, jnp.concatenate([obs, act], -1))
        return 0.5 * jnp.mean((q[0] - target) ** 2) + 0.5 * jnp.mean((q[1] - target) ** 2)

    variants = {"two products (TwinQ)": jax.jit(jax.value_and_grad(two_products)),
                "one batched product (vmap)": jax.jit(jax.value_and_grad(one_batched))}
    outputs = {name: jax.tree_util.tree_leaves(f(params)) for name, f in variants.items()}
    a, b = outputs.values()
    same = all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a, b, strict=True))
    largest = max(float(np.max(np.abs(np.asarray(x) - np.asarray(y)))) for x, y in zip(a, b, strict=True))
    best: dict[str, float] = {}
    for _ in range(3):
        for name, f in variants.items():
            jax.block_until_ready(f(params))
            start = time.perf_counter()
            for _ in range(repeats):
                out = f(params)
            jax.block_until_ready(out)
            best[name] = min(best.get(name, np.inf), (time.perf_counter() - start) / repeats * 1e6)
    return {"width": width, "batch": batch, "us_per_call": {k: round(v, 1) for k, v in best.items()},
            "bit_identical": same, "largest_difference": largest}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=300)
    args = parser.parse_args()
    started, cpu = time.perf_counter(), time.process_time()
    rows = [measure(64, 128, args.repeats), measure(256, 256, max(1, args.repeats // 4))]
    for row in rows:
        print(json.dumps(row))
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    print(json.dumps({"machine": platform.processor() or platform.machine(), "wall_s": round(wall, 1),
                      "cpu_s": round(cpu, 1)}))


if __name__ == "__main__":
    main()
