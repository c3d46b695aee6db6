"""Env-steps/s of motorsynergy SAC/TD3 on HalfCheetah-v5 vs Stable-Baselines3 and a bare jitted update loop.

All in one run, on the same machine, alternating the contenders ``--repeats`` times:

* ``bare``: the SAC ``update`` alone (the ceiling): jitted, state donated, one fixed device batch,
  synchronised every step, no env, no buffer.
* ``ours-sac`` / ``ours-td3``: the full training loop (``motorsynergy.rl.Trainer``) with the
  reference settings (256x256, batch 256, 1M buffer, one update per env step), training
  steps only (after the 1000 warm-up steps and a compile epoch; no evaluation).
* ``sb3-sac`` / ``sb3-td3``: SB3 2.9 + torch 2.13 CPU (1 thread) with identical hyper-parameters,
  run by ``benchmarks/sb3_worker.py`` in ``benchmarks/.venv-sb3``.

Run from the repository root (XLA single-threaded, as the CLI sets it)::

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        PYTHONPATH=src python benchmarks/bench_rl_speed.py --steps 2000 --repeats 2
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.rl import SACConfig, TD3Config, TrainConfig, Trainer
from motorsynergy.rl.common.buffer import Batch
from motorsynergy.rl.sac.update import init_state, make_update

ROOT = Path(__file__).resolve().parents[1]
SB3_PYTHON = ROOT / "benchmarks" / ".venv-sb3" / "bin" / "python"


def bare(steps: int) -> float:
    cfg = SACConfig()
    update = jax.jit(make_update(cfg, 6), donate_argnums=0)
    state = init_state(cfg, 17, 6, jax.random.PRNGKey(0))
    rng = np.random.default_rng(0)
    batch = Batch(*(jnp.asarray(rng.normal(size=s).astype(np.float32))
                    for s in ((256, 17), (256, 6), (256,), (256, 17), (256,))))
    for i in range(200):
        state, m = update(state, batch, jax.random.PRNGKey(i))
    m["critic_loss"].block_until_ready()
    t0 = time.perf_counter()
    for i in range(steps):
        state, m = update(state, batch, jax.random.PRNGKey(i))
        m["critic_loss"].block_until_ready()
    return steps / (time.perf_counter() - t0)


def ours(algo: str, steps: int) -> float:
    algo_config = SACConfig() if algo == "sac" else TD3Config()
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(TrainConfig(env_id="HalfCheetah-v5", algo=algo, algo_config=algo_config, epochs=2,
                                      epoch_length=steps, warmup_steps=1000, eval_episodes=0,
                                      checkpoint_every=10, results=tmp))
        rows = []
        trainer.run(progress_fn=lambda step, m: rows.append(m["train/sps"]))
    return rows[-1]  # the second epoch: compiled, buffer past the warm-up


def sb3(algo: str, steps: int) -> float:
    out = subprocess.run([str(SB3_PYTHON), str(ROOT / "benchmarks" / "sb3_worker.py"), "speed", "--algo", algo,
                          "--steps", str(steps)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["steps_per_s"]


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "speed.json"))
    args = p.parse_args()
    runs = {"bare": lambda: bare(args.steps), "ours-sac": lambda: ours("sac", args.steps),
            "sb3-sac": lambda: sb3("sac", args.steps), "ours-td3": lambda: ours("td3", args.steps),
            "sb3-td3": lambda: sb3("td3", args.steps)}
    results: dict[str, list[float]] = {k: [] for k in runs}
    for r in range(args.repeats):
        for name, fn in runs.items():
            results[name].append(fn())
            print(f"repeat {r} {name}: {results[name][-1]:.1f} steps/s", flush=True)
    med = {k: statistics.median(v) for k, v in results.items()}
    summary = {"raw": results, "median": med, "sac_vs_sb3": med["ours-sac"] / med["sb3-sac"],
               "td3_vs_sb3": med["ours-td3"] / med["sb3-td3"], "sac_vs_bare": med["ours-sac"] / med["bare"],
               "steps": args.steps, "repeats": args.repeats, "jax_backend": jax.default_backend(),
               "python": sys.version.split()[0]}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
