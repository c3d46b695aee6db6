"""What share of one core's arithmetic ceiling the SAC training loop uses, and where the rest of a step goes.

In one process, on one core (run it under ``taskset -c N``), for each network width:

* **ceiling**: the single-thread float32 matmul rate, GFLOP/s of a jitted 1024x1024x1024 product;
* **flops per env step**: XLA's own count (``cost_analysis``) of the jitted learning call (one SAC update
  and the next exploration action);
* **loop**: env steps/s of the training loop (``Collector.learn``: env step, buffer insert and sample,
  the jitted call, reading the action), wall time and CPU time of the process;
* **components**, each timed alone: the env step with a random action, the buffer sample, the jitted call
  on a fixed batch (synchronised), and the end-of-epoch metric read per step;
* **share** = flops per step x loop steps/s / ceiling.

``--seeds 1 3 8 --seed-batching vmap`` measures each count of seeds trained together in the process (the
learner states stacked and ``jax.vmap``-ed: one call for all seeds); steps/s and shares are then totals
over the seeds, and the flops per step are per seed (docs/benchmarks.md, section 15). ``--learner-state leaves
flat`` measures the learner state held one buffer per array and as flat buffers (section 16).

Run from the repository root (XLA single-threaded, as the jobs run)::

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        taskset -c 1 .venv/bin/python benchmarks/bench_rl_ceiling.py --hidden 256 64 --steps 2000
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.rl import SACConfig, TrainConfig, Trainer
from motorsynergy.rl.common.config import LEARNER_STATES

ROOT = Path(__file__).resolve().parents[1]


def timed(fn, repeats: int = 1) -> tuple[float, float]:
    """(wall s, CPU s of this process) of ``repeats`` calls, the best of three."""
    best = (np.inf, np.inf)
    for _ in range(3):
        w, c = time.perf_counter(), time.process_time()
        for _ in range(repeats):
            fn()
        best = min(best, (time.perf_counter() - w, time.process_time() - c))
    return best


def matmul_ceiling(n: int = 1024) -> float:
    """Single-thread float32 GFLOP/s of one jitted n x n x n product."""
    a = jnp.asarray(np.random.default_rng(0).normal(size=(n, n)).astype(np.float32))
    f = jax.jit(lambda x: x @ x)
    f(a).block_until_ready()
    wall, _ = timed(lambda: f(a).block_until_ready(), 5)
    return 2 * n**3 * 5 / wall / 1e9


def measure(hidden: int, batch: int, steps: int, env_id: str, n_seeds: int = 1,
            seed_batching: str = "loop", learner_state: str = "leaves") -> dict[str, float]:
    """One width's figures; with ``n_seeds`` > 1 the loop steps every seed each env step (rates are totals)."""
    tmp = tempfile.mkdtemp()
    trainer = Trainer(TrainConfig(env_id=env_id, algo="sac", algo_config=SACConfig(hidden=(hidden, hidden)),
                                  seeds=tuple(range(1, n_seeds + 1)), seed_batching=seed_batching,
                                  learner_state=learner_state,
                                  epochs=1, epoch_length=steps, warmup_steps=1000, batch_size=batch,
                                  eval_episodes=0, checkpoint_every=10, results=tmp))
    trainer.collector.warmup(1000)
    trainer.collector.learn(200, trainer.seed_batch)  # compile
    batch_np = trainer.buffer.sample(trainer.rngs, batch)
    obs = np.zeros((n_seeds, trainer.spec.obs_dim), np.float32)
    seeds = trainer.seed_batch
    if isinstance(seeds.state, list):  # looped seeds: one seed's call
        # seed 0's batch: one packed array now, a Batch of five arrays before (docs/benchmarks.md, section 12)
        first = batch_np[0] if isinstance(batch_np, np.ndarray) else type(batch_np)(*(x[0] for x in batch_np))
        flops = float(seeds.step_fn.lower(seeds.state[0], first, obs[0]).compile().cost_analysis()["flops"])
    else:  # vmapped seeds: one call for all of them, counted per seed
        flops = float(seeds.step_fn.lower(seeds.state, batch_np, obs).compile().cost_analysis()["flops"]) / n_seeds
    # the loop
    w, c = time.perf_counter(), time.process_time()
    _, metrics = trainer.collector.learn(steps, trainer.seed_batch)
    loop_wall, loop_cpu = time.perf_counter() - w, time.process_time() - c
    read_wall, _ = timed(lambda: seeds.stack_metrics(metrics, trainer.metric_names))
    # components
    env = trainer.envs[0]
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    env_wall, _ = timed(lambda: env.step(rng.uniform(-1, 1, trainer.spec.act_dim)), 500)
    sample_wall, _ = timed(lambda: trainer.buffer.sample(trainer.rngs, batch), 500)

    def call() -> None:
        seeds.learn(batch_np, obs)

    call_wall, call_cpu = timed(call, 500)
    return {"hidden": hidden, "batch": batch, "seeds": n_seeds, "seed_batching": seed_batching,
            "learner_state": learner_state,
            "flops_per_step": flops, "loop_steps_per_s": n_seeds * steps / loop_wall,
            "loop_cpu_per_wall": loop_cpu / loop_wall,
            "env_step_us": env_wall / 500 * 1e6, "sample_us": sample_wall / 500 * 1e6,
            "call_us": call_wall / 500 * 1e6, "call_cpu_us": call_cpu / 500 * 1e6,
            "metric_read_us_per_step": read_wall / steps * 1e6,
            "loop_us_per_step": loop_wall / steps * 1e6}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--hidden", type=int, nargs="+", default=[256, 64])
    p.add_argument("--batch", type=int, nargs="+", default=None, help="batch per width (default 256, 128 at 64)")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--env", default="HalfCheetah-Energy0-v0")
    p.add_argument("--seeds", type=int, nargs="+", default=[1],
                   help="seeds per process; each count is measured (steps/s and shares are totals over the seeds)")
    p.add_argument("--seed-batching", choices=("loop", "vmap"), default="loop",
                   help="how a count above 1 holds its seeds (1 seed is always the single-seed path)")
    p.add_argument("--learner-state", nargs="+", choices=LEARNER_STATES, default=["leaves"],
                   help="TrainConfig.learner_state; each is measured (against the same ceiling)")
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "ceiling.json"))
    args = p.parse_args()
    ceiling = matmul_ceiling()
    rows = []
    for i, hidden in enumerate(args.hidden):
        batch = args.batch[i] if args.batch else (128 if hidden <= 64 else 256)
        for n_seeds, layout in ((n, layout) for n in args.seeds for layout in args.learner_state):
            mode = args.seed_batching if n_seeds > 1 else "loop"  # one seed: the shipped single-seed path
            row = measure(hidden, batch, args.steps, args.env, n_seeds, mode, layout)
            row["ceiling_gflops"] = ceiling
            row["share_of_ceiling"] = row["flops_per_step"] * row["loop_steps_per_s"] / (ceiling * 1e9)
            row["call_share_of_ceiling"] = (n_seeds * row["flops_per_step"] / (row["call_us"] * 1e-6)
                                            / (ceiling * 1e9))
            rows.append(row)
            print(json.dumps(row), flush=True)
    out = {"rows": rows, "machine": platform.processor() or platform.machine(), "jax": jax.__version__,
           "backend": jax.default_backend()}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
