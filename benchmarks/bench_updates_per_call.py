"""K updates per call (``--updates-per-call K``): its speed, and its effect on learning, against K = 1.

Two parts, both on HalfCheetah-Energy0-v0 SAC with XLA single-threaded (run under ``taskset -c N``):

* ``speed``: for each width and each K, env-steps/s of the training loop (``Collector.learn``) after the
  warm-up and the compile, with the wall and CPU time of the process; the K values are interleaved in
  rounds so that a change of machine load hits them alike, and the best round is reported;
* ``learning``: the same seeds trained for ``--epochs`` epochs with K = 1 and K = ``--k``, the evaluation
  return P (``eval/ori_return_mean``) of each epoch; reported: the mean of the last 3 epochs per seed and
  the paired difference (K minus 1) over the seeds. A deviation is recommended for a scale only when it
  leaves the learning curve within the seed-to-seed spread.

Run from the repository root::

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        taskset -c 1 .venv/bin/python benchmarks/bench_updates_per_call.py speed --hidden 64 256 --k 1 4 16
    ... bench_updates_per_call.py learning --hidden 64 --k 4 --seeds 1 2 3 --epochs 30
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from motorsynergy.rl import SACConfig, TrainConfig, Trainer

ENV = "HalfCheetah-Energy0-v0"


def _trainer(hidden: int, k: int, seeds: tuple[int, ...], results: str, **kw) -> Trainer:
    batch = 256 if hidden >= 256 else 128
    return Trainer(TrainConfig(env_id=ENV, algo="sac", algo_config=SACConfig(hidden=(hidden, hidden)),
                               seeds=seeds, batch_size=batch, updates_per_call=k, results=results, **kw))


def speed(args: argparse.Namespace) -> dict:
    out: dict = {}
    for hidden in args.hidden:
        trainers = {k: _trainer(hidden, k, (1,), tempfile.mkdtemp(), epochs=1, eval_episodes=0, buffer_size=20_000)
                    for k in args.k}
        for t in trainers.values():
            t.collector.warmup(1000)
            t.collector.learn(max(args.k) * 4, t.seed_batch)  # the compile (and the shorter last call)
        best: dict[int, tuple[float, float]] = {k: (np.inf, np.inf) for k in args.k}
        for _ in range(args.rounds):
            for k, t in trainers.items():
                w, c = time.perf_counter(), time.process_time()
                t.collector.learn(args.steps, t.seed_batch)
                best[k] = min(best[k], (time.perf_counter() - w, time.process_time() - c))
        out[str(hidden)] = {str(k): {"steps_per_s": args.steps / best[k][0], "wall_s": best[k][0],
                                     "cpu_s": best[k][1]} for k in args.k}
        base = out[str(hidden)][str(args.k[0])]["steps_per_s"]
        for k in args.k:
            row = out[str(hidden)][str(k)]
            print(f"{hidden}x{hidden} K={k:3d}: {row['steps_per_s']:8.1f} env-steps/s "
                  f"({row['steps_per_s'] / base:.2f}x K={args.k[0]}), wall {row['wall_s']:.2f} s, "
                  f"CPU {row['cpu_s']:.2f} s", flush=True)
    return out


def _curve(results: Path, seed: int) -> np.ndarray:
    run = next(results.glob(f"*/*/*/seed-{seed}"))
    rows = np.genfromtxt(run / "progress.csv", delimiter=",", names=True, deletechars="")
    return np.atleast_1d(rows["eval/ori_return_mean"])


def learning(args: argparse.Namespace) -> dict:
    out: dict = {"epochs": args.epochs, "seeds": args.seeds, "hidden": args.hidden[0]}
    finals: dict[int, list[float]] = {}
    for k in (1, args.k[-1]):
        folder = Path(tempfile.mkdtemp())
        w, c = time.perf_counter(), time.process_time()
        _trainer(args.hidden[0], k, tuple(args.seeds), str(folder), epochs=args.epochs, eval_episodes=1,
                 checkpoint_every=args.epochs, seed_batching="loop").run()
        wall, cpu = time.perf_counter() - w, time.process_time() - c
        curves = {s: _curve(folder, s) for s in args.seeds}
        finals[k] = [float(curves[s][-3:].mean()) for s in args.seeds]
        out[f"K={k}"] = {"final_P": finals[k], "curves": {str(s): curves[s].tolist() for s in args.seeds},
                         "wall_s": wall, "cpu_s": cpu}
        print(f"K={k}: final P per seed {np.round(finals[k], 1).tolist()}, mean {np.mean(finals[k]):.1f}; "
              f"wall {wall:.0f} s, CPU {cpu:.0f} s", flush=True)
    diff = np.subtract(finals[args.k[-1]], finals[1])
    spread = float(np.std(finals[1], ddof=1)) if len(args.seeds) > 1 else float("nan")
    out["paired_difference"] = {"mean": float(diff.mean()), "per_seed": diff.tolist(),
                                "seed_sd_at_K1": spread}
    print(f"paired difference K={args.k[-1]} - K=1: mean {diff.mean():.1f} "
          f"(per seed {np.round(diff, 1).tolist()}); seed-to-seed sd at K=1: {spread:.1f}")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("part", choices=("speed", "learning"))
    parser.add_argument("--hidden", type=int, nargs="+", default=[64, 256])
    parser.add_argument("--k", type=int, nargs="+", default=[1, 4, 16])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    result = {"machine": platform.processor() or platform.machine(), "date": time.strftime("%Y-%m-%d"),
              args.part: speed(args) if args.part == "speed" else learning(args)}
    if args.out:
        args.out.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
