"""``--config FILE``: a TOML, YAML or JSON file holding the same fields as the flags.

The file is the command's config dataclass as a nested mapping, keys = field names
(``batch_size``, not ``--batch-size``), nested configs as tables::

    # train.toml (motorsynergy train --config train.toml)     # run.toml (motorsynergy run --config run.toml)
    env_id = "HalfCheetah-Energy0-v0"                         [train]
    algo = "sac"                                              env_id = "HalfCheetah-Energy0-v0"
    seeds = [1, 2]                                            epochs = 100
    [algo_config]                                             [train.algo_config]
    hidden = [64, 64]                                         hidden = [64, 64]
                                                              [collect]
                                                              n_episodes = 10

Flags given on the command line override the file. Unknown keys are errors with the close
matches. A finished run's ``run.json`` is accepted as a config: its ``config`` entry is the
complete training config, so ``motorsynergy run --config <run>/run.json --experiment again``
repeats that run (for ``run`` it becomes the ``train`` table).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError

__all__ = ["SUFFIXES", "is_run_json", "read_config_file"]

SUFFIXES = (".toml", ".yaml", ".yml", ".json")


class DuplicateKeyError(ValueError):
    """A mapping in a config file names one key twice (the last would silently win)."""


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    keys = [k for k, _ in pairs]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise DuplicateKeyError(f"the key(s) {twice} appear twice in one mapping; one value would be ignored")
    return dict(pairs)


def _load_yaml(text: str) -> Any:
    """``yaml.safe_load`` (plain data only, never objects) that refuses a key given twice in a mapping."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    def mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict[str, Any]:
        return _no_duplicates([(loader.construct_object(k, deep=True), loader.construct_object(v, deep=True))
                               for k, v in node.value])

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    return yaml.load(text, Loader=Loader)


def is_run_json(data: dict[str, Any]) -> bool:
    """Whether ``data`` is a training run's ``run.json`` (it has the training ``config`` and a ``status``)."""
    return isinstance(data.get("config"), dict) and "status" in data and "env_id" in data


def read_config_file(path: str | os.PathLike[str], *, train_key: str | None = None) -> dict[str, Any]:
    """The mapping of a config file; a ``run.json`` gives its training config (under ``train_key`` if set).

    Raises :class:`MotorsynergyError` for a missing file, an unknown suffix, a syntax error or a
    top level that is not a mapping.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise MotorsynergyError(f"unknown config file type {suffix or '(none)'!r}", where=str(path),
                                fix=f"use one of {', '.join(SUFFIXES)}")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise MotorsynergyError(f"not a text file (byte {exc.start} is not UTF-8)", where=str(path),
                                fix="pass a TOML, YAML or JSON config file") from exc
    except OSError as exc:
        raise MotorsynergyError(f"cannot read the config file: {exc.strerror or exc}", where=str(path),
                                fix="check the path given to --config") from exc
    try:
        if suffix == ".toml":
            import tomllib

            data: Any = tomllib.loads(text)
        elif suffix in (".yaml", ".yml"):
            data = _load_yaml(text)
        else:
            data = json.loads(text, object_pairs_hook=_no_duplicates)
    except Exception as exc:  # each parser has its own error type; all mean the same here
        raise MotorsynergyError(f"not valid {suffix[1:].upper()}: {exc}", where=str(path),
                                fix="fix the syntax error at the place named") from exc
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise MotorsynergyError(f"the file must hold a mapping of field names, got {type(data).__name__}",
                                where=str(path), fix="e.g. 'epochs = 100' (TOML) or 'epochs: 100' (YAML)")
    if is_run_json(data):
        config = dict(data["config"])
        return {train_key: config} if train_key else config
    return data
