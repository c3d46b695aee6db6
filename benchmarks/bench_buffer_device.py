"""Where the replay buffer lives (``--buffer-device host|device``): env-steps/s of the training loop with each.

HalfCheetah-Energy0-v0 SAC, one seed, XLA single-threaded (run under ``taskset -c N``); after the warm-up and
the compile, the two buffers are timed in interleaved rounds (a change of machine load hits both alike) and
the best round of each is reported with its wall and CPU time. Both give the same numbers
(``tests/rl/test_device_buffer.py``); this measures only the cost. On a CPU the "device" is host memory, so
this shows the dispatch overhead of the device path; ``benchmarks/gpu_check.py`` is the GPU measurement.

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        taskset -c 1 .venv/bin/python benchmarks/bench_buffer_device.py --hidden 64 256 --out FILE.json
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

ENV = "HalfCheetah-Energy0-v0"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--hidden", type=int, nargs="+", default=[64, 256])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--buffer-size", type=int, default=100_000)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    out: dict = {"machine": platform.processor() or platform.machine(), "backend": jax.default_backend(),
                 "date": time.strftime("%Y-%m-%d"), "steps": args.steps}
    for hidden in args.hidden:
        trainers = {}
        for where in ("host", "device"):
            config = TrainConfig(env_id=ENV, algo_config=SACConfig(hidden=(hidden, hidden)), epochs=1,
                                 eval_episodes=0, buffer_size=args.buffer_size, buffer_device=where,
                                 batch_size=256 if hidden >= 256 else 128, results=tempfile.mkdtemp())
            trainer = Trainer(config)
            trainer.collector.warmup(1000)
            trainer.collector.learn(20, trainer.seed_batch)  # the compile
            trainers[where] = trainer
        best = {where: (np.inf, np.inf) for where in trainers}
        for _ in range(args.rounds):
            for where, trainer in trainers.items():
                w, c = time.perf_counter(), time.process_time()
                _, metrics = trainer.collector.learn(args.steps, trainer.seed_batch)
                jax.block_until_ready(metrics[-1])
                best[where] = min(best[where], (time.perf_counter() - w, time.process_time() - c))
        out[str(hidden)] = {where: {"steps_per_s": args.steps / wall, "wall_s": wall, "cpu_s": cpu}
                            for where, (wall, cpu) in best.items()}
        host = out[str(hidden)]["host"]["steps_per_s"]
        for where, row in out[str(hidden)].items():
            print(f"{hidden}x{hidden} buffer on {where:6s}: {row['steps_per_s']:7.1f} env-steps/s "
                  f"({row['steps_per_s'] / host:.2f}x host), wall {row['wall_s']:.2f} s, CPU {row['cpu_s']:.2f} s",
                  flush=True)
    if args.out:
        args.out.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
