"""Do XLA's CPU runtime options speed up the learning call? Each option in a fresh process, twice.

For every setting of ``XLA_FLAGS`` (on top of the single-threaded defaults), a child process pinned to
one core measures

* the jitted SAC learning call at the shipped batches (64×64 at batch 128, 256×256 at batch 256; the best
  of two learner builds, as in ``bench_call_floor.py``) and the matmul ceiling of the same process;
* a short training run (HalfCheetah-Energy0-v0, 64×64, 500 warm-up + 3 000 steps) with its wall and
  CPU time and a hash of the final learner state: an option that changes the numbers shows a new hash.

The settings run in turn, and the whole round twice, so that the VM's drift shows beside any gain::

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_xla_flags.py --core 1 --out benchmarks/out/xla_flags.json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASE = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
SETTINGS = ("", "--xla_cpu_use_thunk_runtime=false", "--xla_cpu_use_xnnpack=true",
            "--xla_cpu_experimental_ynn_fusion_type=1", "--xla_cpu_use_onednn=true")

CHILD = r"""
import hashlib, json, sys, tempfile, time
sys.path.insert(0, sys.argv[1])
import jax, numpy as np
import bench_call_floor as floor
from motorsynergy.rl import SACConfig, TrainConfig, Trainer
out = {"ceiling_gflops": floor.matmul_ceiling()}
for hidden, batch in ((64, 128), (256, 256)):
    out[f"call_us_{hidden}x{hidden}_b{batch}"] = min(
        floor.measure_batch(hidden, batch, "HalfCheetah-Energy0-v0")[0]["call_us"] for _ in range(2))
trainer = Trainer(TrainConfig(env_id="HalfCheetah-Energy0-v0", algo="sac", algo_config=SACConfig(hidden=(64, 64)),
                              epochs=2, epoch_length=1500, warmup_steps=500, batch_size=128, eval_episodes=0,
                              checkpoint_every=10, results=tempfile.mkdtemp()))
wall, cpu = time.perf_counter(), time.process_time()
trainer.run()
out["train_wall_s"], out["train_cpu_s"] = time.perf_counter() - wall, time.process_time() - cpu
digest = hashlib.sha256()
for leaf in jax.tree_util.tree_leaves(trainer.seed_batch.state):
    digest.update(np.asarray(leaf).tobytes())
out["state_hash"] = digest.hexdigest()[:16]
print(json.dumps(out))
"""


def measure(flags: str, core: int) -> dict:
    env = dict(os.environ, XLA_FLAGS=f"{BASE} {flags}".strip())
    done = subprocess.run(["taskset", "-c", str(core), sys.executable, "-c", CHILD, str(ROOT / "benchmarks")],
                          env=env, capture_output=True, text=True, check=True)
    return {"flags": flags, **json.loads(done.stdout.strip().splitlines()[-1])}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--core", type=int, default=1)
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "out" / "xla_flags.json")
    args = p.parse_args()
    sys.path.insert(0, str(ROOT / "src"))
    from motorsynergy.experiments.cost import cpu_model

    wall = time.perf_counter()
    rows = []
    for round_ in range(args.rounds):
        for flags in SETTINGS:
            row = {"round": round_, **measure(flags, args.core)}
            rows.append(row)
            print(json.dumps(row), flush=True)
    children = os.times()
    out = {"machine": cpu_model(), "date": time.strftime("%Y-%m-%d"), "rows": rows,
           "wall_s": time.perf_counter() - wall,
           "children_cpu_s": children.children_user + children.children_system}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps({k: v for k, v in out.items() if k != "rows"}))


if __name__ == "__main__":
    main()
