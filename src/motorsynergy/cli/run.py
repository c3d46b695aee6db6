"""``motorsynergy run``: train -> collect -> analyze -> summarize -> report in one command.

A thin call to ``motorsynergy.experiments.run_pipeline``. Run the same command again after an
interruption: finished work is skipped, the rest is done. The flags are generated from
``PipelineConfig``; its nested training config gives the same flags as ``motorsynergy train``.
"""

from __future__ import annotations

import argparse
from typing import Any

DESCRIPTION = """Train -> collect -> analyze -> summarize -> report in one command. Run the same command again
after an interruption: finished work is skipped, the rest is done.

The training flags are those of motorsynergy train; --config FILE (TOML, YAML, JSON) holds the
same fields (training fields in a [train] table), and a finished run's run.json repeats that
run: motorsynergy run --config results/x/ENV/sac/seed-1/run.json --experiment again.

Several seeds' runs are collected side by side, one process per core; on a machine with three
cores or more, checkpoints are also collected while the runs train, on the cores the training
leaves free. MOTORSYNERGY_COLLECT_PROCESSES=N caps both (docs/pipeline.md, "Collection").
"""

__all__ = ["DESCRIPTION", "HELP", "RAW_DESCRIPTION", "USAGE", "add_arguments", "handle"]

HELP = "train -> collect -> analyze -> summarize -> report in one command (resumable)"
USAGE = "motorsynergy run [--config FILE] [--env ID] [--algo NAME] [flags below]"
#: Keep the description's line breaks in ``--help``.
RAW_DESCRIPTION = True


def _options() -> Any:
    from motorsynergy.cli._training import training_options
    from motorsynergy.experiments.config import PipelineConfig

    # the flag is the config key (collect.n_episodes: --n-episodes); the short forms stay as aliases
    return training_options(PipelineConfig, "train", rename={
        "collect.n_episodes": "n-episodes", "collect.n_steps": "n-steps", "collect.seed": "collect-seed"},
        alias={"collect.n_episodes": "episodes", "collect.n_steps": "steps"}, skip=("log",))


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.rollouts.dispatch import prefer_single_threaded_xla

    prefer_single_threaded_xla()  # before JAX starts: one single-threaded XLA process per core is fastest
    import sys

    from motorsynergy.cli._training import build_config, config_from_args
    from motorsynergy.experiments import PipelineConfig, Progress, run_pipeline
    from motorsynergy.tasks import make

    options = args.options
    values = config_from_args(args, options, PipelineConfig, "train")
    config = build_config(PipelineConfig, values, str(args.config or "command line"), options)
    if "train" in config.stages:  # a bad id or parameter fails now, before any display
        make(config.env_id, **dict(config.train.env_kwargs)).close()
    from motorsynergy.experiments.follow_collect import follow_processes
    from motorsynergy.experiments.parallel_collect import collect_processes

    stream = None if args.no_progress else sys.stdout
    n_runs = len(config.run_dirs())
    # the seeds' runs collected side by side, and while they train on the cores the training leaves free
    run_pipeline(config, progress=Progress(stream, verbose=args.verbose),
                 collect_processes=collect_processes(n_runs), collect_during_training=follow_processes(n_runs))
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from motorsynergy.cli._training import add_shared_flags

    options = _options()
    options.add_to(parser, "training, rollouts and analysis (PipelineConfig)")
    add_shared_flags(parser)
    parser.add_argument("-v", "--verbose", action="store_true", help="also list work already done")
    parser.set_defaults(options=options)
