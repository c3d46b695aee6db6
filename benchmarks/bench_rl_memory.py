"""Peak memory (max RSS) of a HalfCheetah-v5 SAC run with a 1M-transition replay buffer.

Three figures, from one process each (``--phase``), so that every peak is its own:

* ``start``: a short run (1000 warm-up steps and one epoch of 300 steps); the buffer's pages are mapped lazily, so
  only the filled part costs memory.
* ``full``: the same, with the buffer filled to 1M transitions first (random data), i.e. the
  steady state of a run past 1M steps.
* ``full-save``: ``full`` plus a checkpoint that stores the buffer (``save_buffer``).

    PYTHONPATH=src python benchmarks/bench_rl_memory.py            # runs the three phases
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np


def phase(name: str) -> dict[str, float]:
    from motorsynergy.rl import TrainConfig, Trainer

    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(TrainConfig(env_id="HalfCheetah-v5", epochs=1, epoch_length=300, eval_episodes=1,
                                      checkpoint_every=10, save_buffer=name == "full-save", results=tmp))
        if name != "start":
            buf = trainer.buffer
            rng = np.random.default_rng(0)
            for field in ("obs", "action", "reward", "next_obs", "terminal"):
                arr = getattr(buf, field)
                arr[...] = rng.random(arr.shape, dtype=np.float32)
            buf.size, buf.pointer = buf.capacity, 0
        trainer.run()
        buffer_mb = sum(getattr(trainer.buffer, f).nbytes for f in ("obs", "action", "reward", "next_obs",
                                                                    "terminal")) / 2**20
    return {"phase": name, "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "buffer_capacity_mb": buffer_mb}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--phase", choices=("start", "full", "full-save"))
    p.add_argument("--out", default=str(Path(__file__).resolve().parent / "out" / "memory.json"))
    args = p.parse_args()
    if args.phase:
        print(json.dumps(phase(args.phase)))
        return
    results = []
    for name in ("start", "full", "full-save"):
        out = subprocess.run([sys.executable, __file__, "--phase", name], capture_output=True, text=True,
                             check=True)
        results.append(json.loads(out.stdout.strip().splitlines()[-1]))
        print(results[-1], flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
