"""The GPU path in under 5 minutes: vmapped SAC seeds on HalfCheetah at 256x256, and agreement with the CPU.

On a machine with a CUDA GPU and ``pip install -e '.[cuda]'``::

    .venv/bin/python benchmarks/gpu_check.py --out benchmarks/out/gpu.json

It prints and writes, on the default JAX device:

* env-steps/s of the training loop (``Collector.learn``: envs on the host, one vmapped learning call per
  env step) for 1, 8 and 32 seeds in one process (``seed_batching="vmap"``), each after its compile;
* the share of a step spent in physics (the envs stepped alone) and in the learner (the vmapped call
  alone on a fixed batch), for each seed count, with the replay ring on the GPU (``buffer_device="device"``,
  the GPU default), and once more for the middle seed count with the host ring, for the gain of the device
  ring, and once with the learner state held as flat buffers (``learner_state="flat"``: three device
  buffers a call instead of 74; docs/benchmarks.md, section 16);
* the first 100 updates' agreement with the CPU: the same seed's losses and parameters after 100
  updates on the same fixed batches, GPU against CPU (``jax.devices("cpu")``), as the largest relative
  difference (float tolerance, not bits: the GPU's kernels sum in another order).

JAX is told not to preallocate 75 % of the GPU's memory (``XLA_PYTHON_CLIENT_PREALLOCATE=false``), as
``reproduce`` would for several processes. Without a GPU it says so and exits 2.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.rl import SACConfig, TrainConfig, Trainer
from motorsynergy.rl.common.buffer import Batch
from motorsynergy.rl.sac.update import init_state, make_update

ROOT = Path(__file__).resolve().parents[1]
ENV = "HalfCheetah-Energy0-v0"


def loop_speed(n_seeds: int, steps: int, buffer_device: str = "device",
               learner_state: str = "leaves") -> dict[str, float]:
    """Steps/s of the loop with ``n_seeds`` vmapped seeds, the replay ring on ``buffer_device`` and the
    learner state held as ``learner_state``, and the physics and learner shares of a step."""
    tmp = tempfile.mkdtemp()
    trainer = Trainer(TrainConfig(env_id=ENV, algo="sac", seeds=tuple(range(1, n_seeds + 1)), epochs=1,
                                  epoch_length=steps, warmup_steps=1000, eval_episodes=0, checkpoint_every=10,
                                  results=tmp, seed_batching="vmap", buffer_device=buffer_device,
                                  learner_state=learner_state))
    trainer.collector.warmup(1000)
    trainer.collector.learn(100, trainer.seed_batch)  # compile
    start = time.perf_counter()
    trainer.collector.learn(steps, trainer.seed_batch)
    loop = (time.perf_counter() - start) / steps
    start = time.perf_counter()
    trainer.collector.warmup(steps)  # the envs (and the buffer) alone
    physics = (time.perf_counter() - start) / steps
    batch = trainer.buffer.sample(trainer.rngs, trainer.config.batch_size)
    obs = np.zeros((n_seeds, trainer.spec.obs_dim), np.float32)
    trainer.seed_batch.learn(batch, obs)
    start = time.perf_counter()
    for _ in range(200):
        trainer.seed_batch.learn(batch, obs)
    learner = (time.perf_counter() - start) / 200
    return {"seeds": n_seeds, "buffer": buffer_device, "learner_state": learner_state,
            "env_steps_per_s": n_seeds / loop,
            "physics_share": physics / loop, "learner_share": learner / loop}


def agreement(updates: int = 100) -> dict[str, float]:
    """Largest relative difference of losses and parameters after ``updates`` SAC updates, GPU vs CPU."""
    cfg = SACConfig()
    rng = np.random.default_rng(0)
    batches = [Batch(*(rng.normal(size=s).astype(np.float32) for s in ((256, 17), (256, 6), (256,), (256, 17),
                                                                          (256,)))) for _ in range(updates)]
    out = {}
    for name, device in (("cpu", jax.devices("cpu")[0]), ("gpu", jax.devices()[0])):
        with jax.default_device(device):
            update = jax.jit(make_update(cfg, 6))
            state = init_state(cfg, 17, 6, jax.random.PRNGKey(0))
            key = jax.random.PRNGKey(1)
            losses = []
            for batch in batches:
                key, k = jax.random.split(key)
                state, metrics = update(state, Batch(*(jnp.asarray(x) for x in batch)), k)
                losses.append(float(metrics["critic_loss"]))
            out[name] = (np.array(losses), jax.device_get(state.policy_params))
    loss_diff = float(np.max(np.abs(out["gpu"][0] - out["cpu"][0]) / np.maximum(np.abs(out["cpu"][0]), 1e-8)))
    leaves = zip(jax.tree.leaves(out["gpu"][1]), jax.tree.leaves(out["cpu"][1]), strict=True)
    param_diff = max(float(np.max(np.abs(g - c)) / max(float(np.max(np.abs(c))), 1e-8)) for g, c in leaves)
    return {"updates": updates, "max_rel_loss_diff": loss_diff, "max_rel_param_diff": param_diff}


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 8, 32])
    p.add_argument("--steps", type=int, default=500)
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "out" / "gpu.json"))
    p.add_argument("--allow-cpu", action="store_true",
                   help="run on the CPU too: checks that the script works, measures nothing about a GPU")
    args = p.parse_args()
    if jax.default_backend() == "cpu" and not args.allow_cpu:
        print("gpu_check: no GPU (JAX's default backend is the CPU): nothing measured; install the CUDA "
              "plugin with pip install -e '.[cuda]' on a machine with an NVIDIA GPU")
        return 2
    result = {"device": str(jax.devices()[0].device_kind), "jax": jax.__version__,
              "loop": [loop_speed(n, args.steps) for n in args.seeds],
              "host_buffer": loop_speed(args.seeds[len(args.seeds) // 2], args.steps, "host"),
              "flat_state": loop_speed(args.seeds[len(args.seeds) // 2], args.steps, "device", "flat"),
              "agreement": agreement()}
    print(json.dumps(result, indent=2))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
