"""The training flags that ``train`` and ``run`` share, and how a command's config is put together.

Both commands generate their flags from the config dataclasses (:mod:`motorsynergy.cli._options`):
``train`` from ``TrainConfig``, ``run`` from ``PipelineConfig``, whose nested ``train`` config is
flattened, so the training flags have the same names in both. The config is then

    dataclass defaults  <-  --config FILE  <-  flags on the command line

(right wins). A few flags are written by hand because they are shorthands or not config fields:
``--config``, ``--seed K`` (= ``--seeds K``), ``--set KEY=VALUE`` (one env override, merged into
``--env-kwargs``), ``--lr`` (every learning rate of the algorithm), ``--log``, ``--no-progress``.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

from motorsynergy.cli._options import Options, build, merge

__all__ = ["add_shared_flags", "build_config", "config_from_args", "training_options"]

#: Flag names kept from before the flags were generated (and shorter to type).
_RENAME = {"env_id": "env"}
_ALIAS = {"algo_config.hidden": "hidden", "algo_config.matmul_dtype": "matmul-dtype",
          "algo_config.variant": "td3-variant"}


def training_options(root: type, train_path: str = "", **extra: Any) -> Options:
    """The generated flags of a command whose training config sits at ``train_path`` in ``root``."""
    prefix = f"{train_path}." if train_path else ""
    rename = {prefix + k: v for k, v in _RENAME.items()} | dict(extra.pop("rename", {}))
    alias = {prefix + k: v for k, v in _ALIAS.items()} | dict(extra.pop("alias", {}))
    flatten = (train_path,) if train_path else ()
    skip = {prefix + "overrides", *extra.pop("skip", ())}  # overrides: set by train's --override KEY=VALUE
    return Options(root, flatten=flatten, rename=rename, alias=alias, skip=skip, **extra)


def add_shared_flags(parser: argparse.ArgumentParser) -> None:
    """The hand-written flags of every training command."""
    group = parser.add_argument_group("config files, shorthands, tracking")
    group.add_argument("--config", metavar="FILE",
                       help="TOML, YAML or JSON file with the same fields as these flags (a finished run's "
                            "run.json works too); flags given here override it")
    group.add_argument("--seed", type=int, help="one seed (same as --seeds K)")
    group.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="one env constructor override (JSON value), repeatable; merged into --env-kwargs")
    group.add_argument("--lr", type=float, help="learning rate of every optimiser of the algorithm")
    group.add_argument("--log", nargs="+", choices=("tensorboard", "wandb"), metavar="{tensorboard,wandb}",
                       help="also send every epoch row (and synergy rows) to TensorBoard and/or W&B")
    group.add_argument("--no-progress", action="store_true", help="no progress display")


def config_from_args(args: argparse.Namespace, options: Options, root: type, train_path: str = "") -> Any:
    """The command's config: defaults, then ``--config``, then the flags; unknown keys are errors."""
    from motorsynergy.cli._config_file import read_config_file
    from motorsynergy.errors import MotorsynergyError
    from motorsynergy.tasks import parse_overrides

    where = str(args.config) if args.config else "command line"
    given = options.values(args)
    given_train = dict(given.get(train_path, {}) if train_path else given)
    values = read_config_file(args.config, train_key=train_path or None) if args.config else {}
    values = merge(values, given)
    train = values.setdefault(train_path, {}) if train_path else values
    if not isinstance(train, dict):
        raise MotorsynergyError(f"{train_path} must be a table of training fields", where=where)
    if args.seed is not None:
        if "seeds" in given_train:
            raise MotorsynergyError("--seed and --seeds given together", where="command line",
                                    fix="use --seeds 1 2 3 for several seeds")
        train["seeds"] = (args.seed,)
    if args.set:
        train["env_kwargs"] = {**dict(train.get("env_kwargs") or {}), **parse_overrides(args.set)}
    if args.lr is not None:
        from motorsynergy.rl.registry import learning_rate_fields

        algo = str(train.get("algo", "sac"))
        config_type = options.algo_configs.get(algo)
        rates = () if config_type is None else learning_rate_fields(config_type, algo, "--lr")
        algo_config = train.setdefault("algo_config", {})
        for name in rates:  # a field given by its own flag wins over --lr
            if name not in given_train.get("algo_config", {}):
                algo_config[name] = args.lr
    if args.log:
        values["log"] = tuple(args.log)
    if "experiment" not in train and train.get("name"):
        train["experiment"] = train["name"]  # the reference's --exp-name named the folder too
    return values


def build_config(root: type, values: Mapping[str, Any], where: str, options: Options) -> Any:
    """``build`` with the command's options (for messages)."""
    return build(root, values, where=where, algo_configs=options.algo_configs)
