"""``motorsynergy collect RUN [--every K] [--episodes 10] [--steps 1000]``: roll out every checkpoint of a run.

A thin call to :func:`motorsynergy.experiments.parallel_collect.collect_runs`. ``RUN`` may also be an
experiment folder: every run under it (each folder with a ``run.json``) is collected, several side by side.
Checkpoints already collected with the same settings are skipped; a missing,
corrupt or stale rollout file is reported and collected again.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from motorsynergy.cli._options import Options, build
from motorsynergy.errors import MotorsynergyError
from motorsynergy.rollouts.config import CollectConfig

DESCRIPTION = (
    "Deterministic, seeded rollouts of every checkpoint of a run (rollouts/<epoch>.npz). Checkpoints "
    "already collected with the same settings are skipped; a missing, corrupt or stale file is reported "
    "and collected again. Several runs (an experiment folder) are collected side by side, one process per "
    "free core; MOTORSYNERGY_COLLECT_PROCESSES=N caps the number (1: one after the other, in this process)."
)

__all__ = ["DESCRIPTION", "HELP", "OPTIONS", "add_arguments", "find_runs", "handle"]

HELP = "deterministic rollouts of every checkpoint of a run (rollouts/<epoch>.npz)"

#: The flags of :class:`CollectConfig` (``--n-episodes``, ``--n-steps``, ``--seed``; the old names stay aliases).
OPTIONS = Options(CollectConfig, alias={"n_episodes": "episodes", "n_steps": "steps"})


def find_runs(path: Path) -> list[Path]:
    """``path`` itself when it is a run folder (has ``run.json``), else every run folder below it."""
    if (path / "run.json").is_file():
        return [path]
    runs = sorted(p.parent for p in path.rglob("run.json"))
    if not runs:
        raise MotorsynergyError(
            "not a run folder and no run folder (with run.json) below it",
            where=str(path),
            fix="pass results/<experiment>/<env-id>/<algo>/seed-<k>, or an experiment folder",
        )
    return runs


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.rollouts.dispatch import prefer_single_threaded_xla, prefer_sync_dispatch

    prefer_single_threaded_xla()
    prefer_sync_dispatch()  # before any JAX computation: this process only evaluates policies
    from motorsynergy.experiments import Progress
    from motorsynergy.experiments.parallel_collect import collect_processes, collect_runs

    config = build(CollectConfig, OPTIONS.values(args), where="command line")
    progress = Progress(verbose=args.verbose)
    todo = []
    for target in args.run:
        runs = find_runs(Path(target))
        for run in runs:
            if len(runs) > 1 and not (run / "checkpoints").is_dir():  # e.g. imported reference data
                progress.emit_line("collect", str(run), "no checkpoints (imported or not trained yet): skipped")
                continue
            todo.append(run)
    # one process per free core, each collecting whole runs (docs/pipeline.md, 'Collection')
    collect_runs(todo, config, every=args.every, epochs=args.epochs, progress=progress,
                 all_checkpoints=args.all_checkpoints, processes=collect_processes(len(todo)))
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run", nargs="+", help="run folder(s), or experiment folder(s) holding runs")
    parser.add_argument("--every", type=int, default=1, metavar="K",
                        help="collect checkpoints whose epoch is a multiple of K (default: all)")
    parser.add_argument("--epochs", type=int, nargs="+", default=None, metavar="E",
                        help="collect exactly these checkpoint epochs instead")
    parser.add_argument("--all-checkpoints", action="store_true",
                        help="also collect checkpoints off the --checkpoint-every grid (such as the one an "
                             "interruption writes); default: the grid and the final epoch only")
    parser.add_argument("-v", "--verbose", action="store_true", help="also list checkpoints already collected")
    OPTIONS.add_to(parser, "collection (the fields of a config file's [collect] table)")
