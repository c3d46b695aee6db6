"""Env-steps/s of motorsynergy SAC/TD3 on HalfCheetah-v5 vs Stable-Baselines3 and a bare jitted update loop.

All in one run, on the same machine, alternating the contenders ``--repeats`` times:

* ``bare``: the SAC ``update`` alone (the ceiling): jitted, state donated, its key split inside the jit,
  one fixed device batch, synchronised every step, no env, no buffer. (An earlier version drew an eager
  ``jax.random.PRNGKey(i)`` per call, 63-91 µs, which made the loop look faster than the bare update.)
* ``bare-bf16`` / ``ours-sac-bf16`` / ``ours-td3-bf16``: the same with ``matmul_dtype="bfloat16"``
  (bfloat16 inputs, float32 accumulation in the hidden x hidden products; everything else float32).
* ``ours-sac`` / ``ours-td3``: the full training loop (``motorsynergy.rl.Trainer``: env steps, host
  buffer insert and sampling, one jitted update + next action per env step) with the reference
  settings (256x256, batch 256, 1M buffer), after the 1000 warm-up steps and the compile; no
  evaluation. Each trainer is built once and continues across repeats.
* ``ours-td3-standard``: TD3 with ``variant="standard"`` (delayed actor), the same algorithm as SB3's TD3;
  ``ours-td3`` is the reference variant, which updates the actor every step (~20 % more arithmetic).
* ``sb3-sac`` / ``sb3-td3``: SB3 2.9 + torch 2.13 CPU (1 thread) with identical hyper-parameters,
  run by ``benchmarks/sb3_worker.py`` in ``benchmarks/.venv-sb3``.

Run from the repository root (XLA single-threaded, as the CLI sets it)::

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        PYTHONPATH=src python benchmarks/bench_rl_speed.py --steps 2000 --repeats 2
"""

from __future__ import annotations

import argparse
import json
import shutil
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


class Bare:
    """The SAC update alone, jitted and donated, on one fixed device batch, synchronised every step."""

    def __init__(self, matmul_dtype: str = "float32") -> None:
        cfg = SACConfig(matmul_dtype=matmul_dtype)
        update = make_update(cfg, 6)

        def step(state, batch):  # the key is split inside the jit, as in the training loop
            key, k = jax.random.split(state.key)
            return update(state.replace(key=key), batch, k)

        self.update = jax.jit(step, donate_argnums=0)
        self.state = init_state(cfg, 17, 6, jax.random.PRNGKey(0))
        rng = np.random.default_rng(0)
        self.batch = Batch(*(jnp.asarray(rng.normal(size=s).astype(np.float32))
                             for s in ((256, 17), (256, 6), (256,), (256, 17), (256,))))
        self(200)

    def __call__(self, steps: int) -> float:
        t0 = time.perf_counter()
        for _ in range(steps):
            self.state, m = self.update(self.state, self.batch)
            m["critic_loss"].block_until_ready()
        return steps / (time.perf_counter() - t0)


class Ours:
    """The full training loop (``Collector.learn``), built once: warm-up and compile happen in ``__init__``."""

    def __init__(self, algo: str, tmp: str, variant: str = "reference", matmul_dtype: str = "float32") -> None:
        algo_config = (SACConfig(matmul_dtype=matmul_dtype) if algo == "sac"
                       else TD3Config(variant=variant, matmul_dtype=matmul_dtype))
        self.trainer = Trainer(TrainConfig(env_id="HalfCheetah-v5", algo=algo, algo_config=algo_config,
                                           epochs=1, epoch_length=1000, warmup_steps=1000, eval_episodes=0,
                                           checkpoint_every=10, results=tmp))
        self.trainer.collector.warmup(1000)  # the warm-up
        self(200)  # compile

    def __call__(self, steps: int) -> float:
        t0 = time.perf_counter()
        self.trainer.collector.learn(steps, self.trainer.seed_batch)
        return steps / (time.perf_counter() - t0)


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
    tmp = tempfile.mkdtemp()
    bare, sac = Bare(), Ours("sac", tmp)
    bare16, sac16 = Bare("bfloat16"), Ours("sac", tmp, matmul_dtype="bfloat16")
    td3, td3_std = Ours("td3", tmp), Ours("td3", tmp, variant="standard")
    td3_16 = Ours("td3", tmp, matmul_dtype="bfloat16")
    runs = {"bare": lambda: bare(args.steps), "ours-sac": lambda: sac(args.steps),
            "bare-bf16": lambda: bare16(args.steps), "ours-sac-bf16": lambda: sac16(args.steps),
            "sb3-sac": lambda: sb3("sac", args.steps), "ours-td3": lambda: td3(args.steps),
            "ours-td3-standard": lambda: td3_std(args.steps), "ours-td3-bf16": lambda: td3_16(args.steps),
            "sb3-td3": lambda: sb3("td3", args.steps)}
    results: dict[str, list[float]] = {k: [] for k in runs}
    for r in range(args.repeats):
        for name, fn in runs.items():
            results[name].append(fn())
            print(f"repeat {r} {name}: {results[name][-1]:.1f} steps/s", flush=True)
    shutil.rmtree(tmp, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in results.items()}
    summary = {"raw": results, "median": med, "sac_vs_sb3": med["ours-sac"] / med["sb3-sac"],
               "td3_vs_sb3": med["ours-td3"] / med["sb3-td3"],
               "td3_standard_vs_sb3": med["ours-td3-standard"] / med["sb3-td3"],
               "sac_vs_bare": med["ours-sac"] / med["bare"],
               "sac_bf16_vs_sb3": med["ours-sac-bf16"] / med["sb3-sac"],
               "sac_bf16_vs_bare_bf16": med["ours-sac-bf16"] / med["bare-bf16"],
               "td3_bf16_vs_sb3": med["ours-td3-bf16"] / med["sb3-td3"],
               "steps": args.steps, "repeats": args.repeats, "jax_backend": jax.default_backend(),
               "python": sys.version.split()[0]}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
