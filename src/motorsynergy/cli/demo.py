"""``motorsynergy demo --out DIR``: the README's main job, a small real experiment end to end.

Trains SAC on paper 2's 4-joint planar arm from two seeds, rolls out every checkpoint,
measures spatial and spatiotemporal synergies and summarises them (a thin call to
:func:`motorsynergy.experiments.demo.run_demo`). A few minutes on 2 cores; run it
again to finish an interrupted demo or to re-print its results.
"""

from __future__ import annotations

import argparse

DESCRIPTION = (
    "The README's main job: SAC on paper 2's 4-joint planar arm from two seeds, every checkpoint rolled "
    "out, synergies measured and summarised (a few minutes on 2 cores). Run it again to finish an "
    "interrupted demo or to re-print its results."
)

__all__ = ["DESCRIPTION", "HELP", "add_arguments", "handle"]

HELP = "a small real experiment end to end: train -> collect -> analyze -> summarize (minutes)"


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.rollouts.dispatch import prefer_single_threaded_xla

    prefer_single_threaded_xla()  # before JAX starts: one single-threaded XLA process per core is fastest
    from motorsynergy.experiments import Progress
    from motorsynergy.experiments.demo import run_demo
    from motorsynergy.experiments.follow_collect import follow_processes
    from motorsynergy.experiments.parallel_collect import collect_processes

    run_demo(args.out, seeds=tuple(args.seeds), epochs=args.epochs, progress=Progress(verbose=args.verbose),
             collect_processes=collect_processes(len(args.seeds)),  # each seed's run on a free core
             collect_during_training=follow_processes(len(args.seeds)))
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="results/demo", help="experiment folder to write (default results/demo)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2], help="training seeds (default 1 2)")
    parser.add_argument("--epochs", type=int, default=20, help="training epochs of 1000 steps (default 20)")
    parser.add_argument("-v", "--verbose", action="store_true", help="also list work already done")
