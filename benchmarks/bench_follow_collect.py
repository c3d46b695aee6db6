"""Collecting checkpoints while the run trains, where a core is free, against collecting after the training.

A machine where the training leaves a core free (a GPU machine, or a CPU with more cores than a job's
training keeps busy) is emulated on two cores: the pipeline's process, hence its training, is pinned to core
0 (``taskset``), and the collecting child, once started, is moved to core 1. Each variant is one fresh process
running the pipeline's train and collect stages on one seed of the demo's arm (``VA4dof-Energy0-v0``, 64x64
SAC, a checkpoint every ``--every`` epochs, 10 x 1000-step rollouts each):

* ``after``: ``collect_during_training=0``, the collect stage after the last training step (on core 0);
* ``during``: ``collect_during_training=1``, a child collecting each grid checkpoint as it appears (on core 1);
  the collect stage then finds them current and collects what is left.

The variants alternate over ``--rounds`` rounds (robust to the machine's slow drifts). Reported per run: wall
time of the whole pipeline, of its train stage and of its collect stage, CPU time of the process and of its
children, how many checkpoints the collect stage still had to collect, and whether both variants wrote the
same rollout arrays::

    .venv/bin/python benchmarks/bench_follow_collect.py --out benchmarks/out/follow_collect.json

``--demo`` measures instead what decides the default on a 2-core machine: ``motorsynergy demo``'s experiment
(two seeds trained in one process, then collected side by side), unpinned, with no collecting child and with
one beside the training, from scratch each time, alternating; wall and CPU time (the process and its
children) and whether the demo's numbers came out the same.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ENV = "VA4dof-Energy0-v0"


def _move_children_to(core: int) -> None:
    """Pin every thread of this process's children to ``core`` (threads started later inherit it)."""
    import multiprocessing

    for child in multiprocessing.active_children():
        for task in Path(f"/proc/{child.pid}/task").glob("*"):
            try:
                os.sched_setaffinity(int(task.name), {core})
            except OSError:
                pass


def one_run(variant: str, results: Path, epochs: int, every: int) -> dict[str, float]:
    """One pipeline in this process (pinned to core 0 by the caller); its timings."""
    from motorsynergy.rollouts.dispatch import prefer_single_threaded_xla

    prefer_single_threaded_xla()
    from motorsynergy.experiments import PipelineConfig, Progress, run_pipeline
    from motorsynergy.rl import SACConfig, TrainConfig
    from motorsynergy.rollouts import CollectConfig

    stages: dict[str, float] = {}

    def on_event(event) -> None:
        if variant == "during":
            _move_children_to(1)
        if "collected while training" in event.detail:
            stages["note"] = event.detail
        if event.action == "finish" and event.stage in ("train", "collect"):
            stages[event.stage] = float(event.seconds or 0.0)
        if event.stage == "collect" and event.action == "done":
            stages["collected_after"] = stages.get("collected_after", 0) + 1

    train = TrainConfig(env_id=ENV, algo="sac", algo_config=SACConfig(hidden=(64, 64)), seeds=(1,), epochs=epochs,
                        checkpoint_every=every, experiment="follow", results=str(results))
    config = PipelineConfig(train=train, collect=CollectConfig(n_episodes=10, n_steps=1000),
                            stages=("train", "collect"))
    wall = time.perf_counter()
    run_pipeline(config, progress=Progress(None, on_event=on_event),
                 collect_during_training=1 if variant == "during" else 0)
    wall = time.perf_counter() - wall
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return {"wall_s": wall, "train_stage_s": stages.get("train", float("nan")),
            "collect_stage_s": stages.get("collect", float("nan")),
            "collected_after_training": stages.get("collected_after", 0), "note": stages.get("note", ""),
            "cpu_s": own.ru_utime + own.ru_stime, "children_cpu_s": children.ru_utime + children.ru_stime}


def one_demo(variant: str, out: Path) -> dict[str, float]:
    """The demo's experiment in this process, unpinned, with or without a child collecting beside training."""
    from motorsynergy.rollouts.dispatch import prefer_single_threaded_xla

    prefer_single_threaded_xla()
    from motorsynergy.experiments import Progress
    from motorsynergy.experiments.demo import run_demo

    wall = time.perf_counter()
    result = run_demo(out, progress=Progress(None), collect_processes=2,
                      collect_during_training=1 if variant == "during" else 0)
    wall = time.perf_counter() - wall
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    table = [[round(float(v), 12) for v in row.values()] for row in result.table]
    return {"wall_s": wall, "cpu_s": own.ru_utime + own.ru_stime,
            "children_cpu_s": children.ru_utime + children.ru_stime, "table": table}


def same_rollouts(a: Path, b: Path) -> bool:
    import numpy as np

    from motorsynergy.rundata import load_rollouts

    files_a, files_b = sorted(a.rglob("rollouts/*.npz")), sorted(b.rglob("rollouts/*.npz"))
    if [f.name for f in files_a] != [f.name for f in files_b] or not files_a:
        return False
    for fa, fb in zip(files_a, files_b, strict=True):
        x, y = load_rollouts(fa), load_rollouts(fb)
        if not all(np.array_equal(getattr(x, k), getattr(y, k)) for k in ("actions", "observations", "lengths")):
            return False
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--epochs", type=int, default=10)
    parser.add_argument("--every", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--demo", action="store_true", help="the demo unpinned, without and with the child")
    parser.add_argument("--one", nargs=2, metavar=("VARIANT", "RESULTS"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        run = one_demo if args.demo else lambda v, r: one_run(v, r, args.epochs, args.every)
        print(json.dumps(run(args.one[0], Path(args.one[1]))))
        return
    if len(os.sched_getaffinity(0)) < 2:
        sys.exit("needs two cores: core 0 for the training, core 1 for the collecting child")
    root = Path(tempfile.mkdtemp(prefix="bench-follow-"))
    rows: list[dict[str, object]] = []
    started = time.perf_counter()
    for round_ in range(args.rounds):
        for variant in (("after", "during") if round_ % 2 == 0 else ("during", "after")):
            results = root / f"{variant}-{round_}"
            env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
            pin = [] if args.demo else ["taskset", "-c", "0"]
            mode = ["--demo"] if args.demo else []
            with (root / f"{variant}-{round_}.err").open("w") as err:
                out = subprocess.run([*pin, sys.executable, __file__, "--epochs", str(args.epochs), "--every",
                                      str(args.every), *mode, "--one", variant, str(results)],
                                     check=True, stdout=subprocess.PIPE, stderr=err, text=True, env=env).stdout
            row = {"variant": variant, "round": round_, **json.loads(out.strip().splitlines()[-1])}
            rows.append(row)
            print(json.dumps({k: v for k, v in row.items() if k != "table"}), flush=True)
    if args.demo:
        same = len({json.dumps(row["table"]) for row in rows}) == 1
    else:
        same = same_rollouts(root / "after-0", root / "during-0")
    summary = {"machine": platform.processor() or platform.machine(), "cores": os.cpu_count(),
               "env": "the demo" if args.demo else ENV, "epochs": args.epochs, "checkpoint_every": args.every,
               "rows": rows, "same_results": same,
               "benchmark_wall_s": time.perf_counter() - started}
    print(f"same results: {same}")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(summary, indent=2))
    for err in root.glob("*.err"):  # the runs' stderr: a traceback of a collecting child would be here
        if "Traceback" in err.read_text():
            print(f"{err.name}:\n{err.read_text()}")
    shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
