r"""``motorsynergy train``: train SAC/TD3 agents (a thin call to :func:`motorsynergy.rl.train`).

Example (the reference's ``softlearning run_example_local examples.development --algorithm SAC
--universe gym --domain HalfCheetah --task Energy0-v0 --exp-name HC_E0_r1 --checkpoint-frequency 100
--total_epoch 3000``; flag map in docs/training.md)::

    motorsynergy train --env HalfCheetah-Energy0-v0 --algo sac --seed 1 --epochs 3000 \
        --checkpoint-every 100 --name HC_E0_r1
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

__all__ = ["DESCRIPTION", "HELP", "RAW_DESCRIPTION", "USAGE", "add_arguments", "handle"]

HELP = "train SAC/TD3 agents with checkpoints, resume and many seeds"
USAGE = "motorsynergy train [--config FILE] [--env ID] [--algo NAME] [flags below]"
#: Keep the description's line breaks in ``--help``.
RAW_DESCRIPTION = True

_XLA_SINGLE_THREAD = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
DESCRIPTION = """Train SAC/TD3 agents: checkpoints, resume, many seeds in one process.

Every field of the training config and of the algorithm's config is a flag; --config FILE
(TOML, YAML, JSON, or a finished run's run.json) gives them from a file, and flags override it.
Example, the reference's HC_E0_r1 run (flag map and config files: docs/training.md):

    motorsynergy train --env HalfCheetah-Energy0-v0 --algo sac --seed 1 --epochs 3000 \\
        --checkpoint-every 100 --name HC_E0_r1
"""


def _options() -> Any:
    from motorsynergy.cli._training import training_options
    from motorsynergy.rl.common.config import TrainConfig

    return training_options(TrainConfig)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags generated from ``TrainConfig`` and the algorithm configs, and the resume/synergy extras."""
    from motorsynergy.cli._training import add_shared_flags

    options = _options()
    options.add_to(p, "training (TrainConfig)")
    add_shared_flags(p)
    extra = p.add_argument_group("resume and buffers")
    extra.add_argument("--save-latest-buffer", action="store_true",
                       help="store the replay buffer in the newest checkpoint only, removing older ones' buffers "
                            "(bit-exact resume at the disk cost of one buffer; what run does); same as "
                            "--save-buffer --buffer-retention latest")
    extra.add_argument("--override", action="append", default=[], metavar="KEY=VALUE",
                       help="with --resume: change a setting mid-run on purpose and record it in run.json "
                            "(lr, actor_lr, gamma, env_kwargs.NAME, batch_size, ...); repeatable")
    syn = p.add_argument_group("synergies (docs/synergy.md)")
    syn.add_argument("--synergy-space", metavar="RUN[:EPOCH]|FILE.npz",
                     help="act in synergy space: k activations mapped through W from a run's collected "
                          "checkpoint (PCA of its actions; default the last) or a `synergy --save-synergies` "
                          "file; stored in env_kwargs")
    syn.add_argument("--k", type=int, help="with --synergy-space: number of synergies (default: VAF >= 90%%)")
    syn.add_argument("--live-synergy", action="store_true",
                     help="after each checkpoint, collect its rollouts and append its synergy metrics to "
                          "<run>/synergy_live.csv (and --log backends); `collect` then skips them")
    syn.add_argument("--live-episodes", type=int, default=10, help="rollouts per live checkpoint (default 10)")
    syn.add_argument("--live-steps", type=int, default=1000, help="steps per live rollout (default 1000)")
    p.set_defaults(options=options)


def handle(args: argparse.Namespace) -> int:
    if "jax" not in sys.modules:  # one single-threaded XLA process per core is fastest here
        os.environ.setdefault("XLA_FLAGS", _XLA_SINGLE_THREAD)
    from motorsynergy.cli._training import build_config, config_from_args
    from motorsynergy.errors import MotorsynergyError
    from motorsynergy.experiments.pipeline import epoch_reporter
    from motorsynergy.experiments.progress import Progress
    from motorsynergy.experiments.tracking import Tracking
    from motorsynergy.rl import TrainConfig, list_checkpoints, train
    from motorsynergy.rl.common.config import config_to_dict
    from motorsynergy.rl.common.rundef import apply_overrides
    from motorsynergy.rundata import run_dir
    from motorsynergy.tasks import make

    options = args.options
    values = config_from_args(args, options, TrainConfig)
    log = tuple(values.pop("log", ()) or ())
    if args.save_latest_buffer:
        values.update(save_buffer=True, buffer_retention="latest")
    if args.synergy_space:
        from motorsynergy.experiments.synergy_space import synergy_basis

        basis = synergy_basis(args.synergy_space, args.k)
        values["env_kwargs"] = {**dict(values.get("env_kwargs") or {}), **basis}
    elif args.k is not None:
        raise MotorsynergyError("--k needs --synergy-space", where="--k", fix="add --synergy-space RUN[:EPOCH]")
    config = build_config(TrainConfig, values, str(args.config or "command line"), options)
    if args.override:
        config = apply_overrides(config, args.override)
    make(config.env_id, **dict(config.env_kwargs)).close()  # a bad id or parameter fails now, before any display
    start = 0
    if config.resume:
        done = list_checkpoints(run_dir(config.results, config.experiment, config.env_id, config.algo,
                                        config.seeds[0]))
        start = done[-1][0] if done else 0
    tracking = Tracking(log, config=config_to_dict(config))
    label = f"{config.env_id}/{config.algo}/seed-" + ",".join(str(s) for s in config.seeds)
    progress = Progress(None if args.no_progress else sys.stderr)
    try:
        reporter = epoch_reporter(progress, label, config.epochs, start)
        live = None
        if args.live_synergy:
            from motorsynergy.experiments.live import LiveSynergy
            from motorsynergy.rollouts import CollectConfig

            live = LiveSynergy(CollectConfig(n_episodes=args.live_episodes, n_steps=args.live_steps),
                               tracking=tracking)
        runs = train(config, progress_fn=tracking.progress_fn(reporter), checkpoint_fn=live)
    finally:
        tracking.close()
    for run in runs:
        print(run)
    if live is not None:
        print(f"live synergy: {live.seconds:.1f} s; rows in <run>/synergy_live.csv")
    return 0
