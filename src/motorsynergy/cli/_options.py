"""Command-line flags generated from the config dataclasses, so every command offers the same names.

A command declares its flags with one :class:`Options` object built from its root config
dataclass (``TrainConfig`` for ``train``, ``PipelineConfig`` for ``run``)::

    OPTIONS = Options(TrainConfig, rename={"env_id": "env"}, alias={"algo_config.hidden": "hidden"})
    OPTIONS.add_to(parser)                  # one flag per field, help = the field's docstring
    values = OPTIONS.values(args)           # nested dict of the flags the user actually gave

Rules (the same for every command):

* a field ``batch_size`` becomes ``--batch-size``; a nested dataclass field is flattened
  (``flatten=("train",)``: the training fields of ``run`` have the same names as in ``train``)
  or prefixed with its name (``collect.n_episodes`` -> ``--collect.n-episodes``);
* ``algo_config`` (typed ``Any``: its type depends on ``--algo``) becomes one flag per field of
  *any* registered algorithm config, ``--algo-config.FIELD``; a field that the chosen algorithm
  lacks is an error naming the algorithms that have it;
* ``bool`` -> ``--flag/--no-flag``; ``tuple[int, ...]`` -> several values; ``X | None`` accepts
  ``none``; ``Literal[...]`` -> choices; a mapping -> a JSON object;
* the help text is the field's docstring (as plain text) and its default;
* argparse defaults are suppressed: a flag not given is absent from :meth:`Options.values`, so that
  a config file (:mod:`motorsynergy.cli._config_file`) can fill it, and flags override the file.

Commands may add their own hand-written flags beside the generated ones (``--seed``, ``--set``,
``--lr``, ``--config``, ``--log``, ...); :meth:`Options.add_to` skips fields listed in ``skip``.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import itertools
import json
import re
import sys
import types
import typing
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from motorsynergy.errors import MotorsynergyError

__all__ = ["ALGO_FIELD", "Flag", "Options", "algo_config_types", "field_docs", "flag_name", "plain_text"]

#: The field whose type depends on the chosen algorithm.
ALGO_FIELD = "algo_config"


def plain_text(text: str) -> str:
    r"""Docstring markup to plain help text: ````x````, ``:func:`x```` and ```x``` become ``x``; one line.

    >>> plain_text("``None`` means :func:`default_config` (see `here`)\n   and more")
    'None means default_config (see here) and more'
    """
    text = re.sub(r":\w+:`~?([^`]*)`", r"\1", text)
    text = re.sub(r"``([^`]*)``", r"\1", text)
    text = re.sub(r"`([^`]*)`", r"\1", text)
    return " ".join(text.split())


@functools.cache
def _module_tree(filename: str) -> ast.Module:
    with open(filename, encoding="utf-8") as handle:
        return ast.parse(handle.read())


def field_docs(cls: type) -> dict[str, str]:
    """``{field: docstring}`` from the string literal under each field of a dataclass (read with ``ast``).

    The class's module file is parsed once (no import of anything else), which keeps ``--help`` fast.
    """
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        filename = getattr(sys.modules.get(klass.__module__), "__file__", None)
        if not filename:
            continue
        tree = _module_tree(filename)
        nodes = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == klass.__name__]
        body = nodes[0].body if nodes else []
        for node, after in itertools.pairwise(body):
            if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                    and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                    and isinstance(after.value.value, str)):
                docs[node.target.id] = plain_text(after.value.value)
    return docs


def flag_name(path: str) -> str:
    """``"algo_config.actor_lr"`` -> ``"--algo-config.actor-lr"``."""
    return "--" + path.replace("_", "-")


def algo_config_types() -> dict[str, type]:
    """``{algorithm name: config dataclass}`` (:func:`motorsynergy.rl.registry.config_types`: one discovery for
    the registry and the command line)."""
    from motorsynergy.rl.registry import config_types

    return config_types()


@dataclass(frozen=True)
class Flag:
    """One generated flag."""

    path: str
    """Dotted path of the field in the root config (``"algo_config.actor_lr"``, ``"collect.n_episodes"``)."""
    names: tuple[str, ...]
    """Option strings, the first is the main one (``("--hidden", "--algo-config.hidden")``)."""
    kind: Any
    """The field's type (after ``Optional`` is removed)."""
    optional: bool
    """``None`` is allowed."""
    default: Any
    help: str
    algos: tuple[str, ...] = ()
    """For ``algo_config.*`` fields: the algorithms whose config has this field."""


def _strip_optional(kind: Any) -> tuple[Any, bool]:
    if typing.get_origin(kind) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(kind) if a is not type(None)]
        if len(args) == 1:
            return args[0], len(args) < len(typing.get_args(kind))
    return kind, False


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def _show(value: Any) -> str:
    if isinstance(value, tuple | list):
        return " ".join(str(v) for v in value) if value else "none"
    if isinstance(value, Mapping):
        return json.dumps(dict(value)) if value else "{}"
    if value is None:
        return "none"
    return str(value)


@dataclass(frozen=True)
class _Invalid:
    """A value that did not convert; :meth:`Options.values` turns it into a one-line error."""

    message: str
    flag: str
    fix: str


def _scalar(kind: Any, optional: bool, name: str) -> Any:
    """An argparse ``type=`` callable for one value of ``kind``."""

    def convert(text: str) -> Any:
        if optional and text.lower() in ("none", "null"):
            return None
        try:
            if kind is int:
                return int(text)
            if kind is float:
                return float(text)
        except ValueError:
            example = "3" if kind is int else "3e-4"
            return _Invalid(f"needs a {kind.__name__}, got {text!r}", name, f"e.g. {name} {example}")
        return text

    convert.__name__ = getattr(kind, "__name__", "value")
    return convert


def _json_object(name: str) -> Any:
    def convert(text: str) -> Any:
        fix = f"""e.g. {name} '{{"energy_weight": 0.5}}' (double quotes inside)"""
        try:
            value = json.loads(text)
        except json.JSONDecodeError as exc:
            return _Invalid(f"not valid JSON: {exc}", name, fix)
        if not isinstance(value, dict):
            return _Invalid(f"needs a JSON object, got {text!r}", name, fix)
        return value

    return convert


class Options:
    """The generated flags of one command (see the module docstring).

    Parameters
    ----------
    root : dataclass type
        The command's config (``TrainConfig``, ``PipelineConfig``).
    flatten : field names of nested dataclasses whose fields get no prefix.
    rename : ``{dotted path: flag stem}``; ``{"env_id": "env"}`` makes ``--env``.
    alias : ``{dotted path: extra flag stem}``; ``{"algo_config.hidden": "hidden"}`` adds ``--hidden``.
    skip : dotted paths that get no flag (the command sets them otherwise).
    algo_configs : the algorithm configs behind ``algo_config`` (default :func:`algo_config_types`).
    """

    def __init__(
        self,
        root: type,
        *,
        flatten: Iterable[str] = (),
        rename: Mapping[str, str] | None = None,
        alias: Mapping[str, str] | None = None,
        skip: Iterable[str] = (),
        algo_configs: Mapping[str, type] | None = None,
    ) -> None:
        self.root = root
        self.flatten = set(flatten)
        self.rename = dict(rename or {})
        self.alias = dict(alias or {})
        self.skip = set(skip)
        self.algo_configs = dict(algo_configs) if algo_configs is not None else algo_config_types()
        self.flags: list[Flag] = []
        self._walk(root, "", "")

    # -- generation ------------------------------------------------------------------------------
    def _names(self, path: str, stem: str) -> tuple[str, ...]:
        main = "--" + self.rename[path] if path in self.rename else flag_name(stem)
        extra = ("--" + self.alias[path],) if path in self.alias else ()
        return (*extra, main) if extra else (main,)

    def _walk(self, cls: type, path_prefix: str, flag_prefix: str) -> None:
        hints = typing.get_type_hints(cls)
        docs = field_docs(cls)
        for f in dataclasses.fields(cls):
            path = path_prefix + f.name
            if path in self.skip:
                continue
            kind, optional = _strip_optional(hints[f.name])
            if dataclasses.is_dataclass(kind):
                self._walk(kind, path + ".", flag_prefix if f.name in self.flatten else flag_prefix + f.name + ".")
                continue
            if f.name == ALGO_FIELD and kind is Any:
                self._walk_algo(path + ".", flag_prefix + f.name + ".")
                continue
            default = _default(f)
            text = docs.get(f.name, "")
            if default is not dataclasses.MISSING:
                text += f" (default: {_show(default)})"
            self.flags.append(Flag(path, self._names(path, flag_prefix + f.name), kind, optional, default, text))

    def _walk_algo(self, path_prefix: str, flag_prefix: str) -> None:
        fields: dict[str, dict[str, tuple[Any, bool, Any, str]]] = {}
        for algo, cls in self.algo_configs.items():
            hints = typing.get_type_hints(cls)
            docs = field_docs(cls)
            for f in dataclasses.fields(cls):
                kind, optional = _strip_optional(hints[f.name])
                fields.setdefault(f.name, {})[algo] = (kind, optional, _default(f), docs.get(f.name, ""))
        for name, per_algo in fields.items():
            path = path_prefix + name
            if path in self.skip:
                continue
            kind, optional, _, text = next(iter(per_algo.values()))
            defaults = {a: d for a, (_, _, d, _) in per_algo.items()}
            if len(set(map(_show, defaults.values()))) == 1 and len(per_algo) == len(self.algo_configs):
                text += f" (default: {_show(next(iter(defaults.values())))})"
            else:
                text += " (default: " + ", ".join(f"{a} {_show(d)}" for a, d in defaults.items()) + ")"
            if len(per_algo) < len(self.algo_configs):
                text += f" [only {', '.join(per_algo)}]"
            self.flags.append(Flag(path, self._names(path, flag_prefix + name), kind, optional,
                                   dataclasses.MISSING, text, tuple(per_algo)))

    # -- argparse ---------------------------------------------------------------------------------
    def add_to(self, parser: argparse.ArgumentParser | Any, title: str = "configuration") -> None:
        """Add every flag to ``parser`` (in a group titled ``title``); defaults are suppressed."""
        group = parser.add_argument_group(title) if hasattr(parser, "add_argument_group") else parser
        algo_group = (parser.add_argument_group(
            "algorithm hyper-parameters", "--algo-config.FIELD sets a field of the chosen --algo's config; "
            "[only X] marks fields that only algorithm X has") if any(f.algos for f in self.flags) else group)
        for flag in self.flags:
            kw: dict[str, Any] = {"dest": "cfg:" + flag.path, "default": argparse.SUPPRESS,
                                  "help": flag.help.replace("%", "%%")}
            kind = flag.kind
            origin = typing.get_origin(kind)
            stem = flag.names[-1].lstrip("-").split(".")[-1].upper().replace("-", "_")
            if kind is bool:
                kw["action"] = argparse.BooleanOptionalAction
            elif origin is typing.Literal:
                kw["choices"] = typing.get_args(kind)
                kw["metavar"] = "{" + ",".join(map(str, kw["choices"])) + "}"
            elif origin in (tuple, list, Sequence) or kind in (tuple, list):
                args = [a for a in typing.get_args(kind) if a is not Ellipsis]
                kw["nargs"] = "+"
                if args and typing.get_origin(args[0]) is typing.Literal:
                    kw["choices"] = typing.get_args(args[0])
                    kw["metavar"] = "{" + ",".join(map(str, kw["choices"])) + "}"
                else:
                    kw["type"] = _scalar(args[0] if args else str, False, flag.names[0])
                    kw["metavar"] = stem
            elif origin in (dict, Mapping) or kind in (dict, Mapping) or origin is typing.Mapping:
                kw["type"] = _json_object(flag.names[0])
                kw["metavar"] = "JSON"
            elif kind in (int, float, str):
                kw["type"] = _scalar(kind, flag.optional, flag.names[0])
                kw["metavar"] = stem
            else:  # Any and other types: JSON if it parses, else the text
                kw["type"] = _json_or_text
                kw["metavar"] = stem
            (algo_group if flag.algos else group).add_argument(*flag.names, **kw)

    def values(self, args: argparse.Namespace) -> dict[str, Any]:
        """The flags given on the command line as a nested dict (``{"algo_config": {"actor_lr": 1e-3}}``)."""
        out: dict[str, Any] = {}
        mine = {"cfg:" + flag.path for flag in self.flags}  # a parser may hold the flags of several Options
        for key, value in vars(args).items():
            if key in mine:
                bad = next((v for v in (value if isinstance(value, list) else [value]) if isinstance(v, _Invalid)),
                           None)
                if bad is not None:
                    raise MotorsynergyError(bad.message, where=bad.flag, fix=bad.fix)
                set_path(out, key[4:], tuple(value) if isinstance(value, list) else value)
        return out


def _json_or_text(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def set_path(tree: dict[str, Any], path: str, value: Any) -> None:
    """``set_path(d, "a.b", 1)``: ``d["a"]["b"] = 1``, making the inner dicts."""
    *heads, last = path.split(".")
    for head in heads:
        tree = tree.setdefault(head, {})
    tree[last] = value


def merge(base: Mapping[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``top`` on top, nested dicts merged key by key (a flag overrides a file entry)."""
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping) and key != "env_kwargs":
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def build(cls: type, values: Mapping[str, Any], *, where: str,
          algo_configs: Mapping[str, type] | None = None) -> Any:
    """An instance of the dataclass ``cls`` from a nested dict; unknown keys are errors with close matches.

    ``algo_config`` is built as the config of ``values["algo"]`` (default ``"sac"``), from the
    ``algo_configs`` types (default :func:`algo_config_types`). Lists become tuples where the
    field is a tuple.
    """
    import difflib

    hints = typing.get_type_hints(cls)
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [k for k in values if k not in names]
    if unknown:
        key = unknown[0]
        close = difflib.get_close_matches(key, list(names), n=3, cutoff=0.5)
        raise MotorsynergyError(
            f"unknown key {key!r} for {cls.__name__}" + (f"; did you mean {' or '.join(map(repr, close))}?"
                                                          if close else ""),
            where=where, fix=f"use the keys {sorted(names)}")
    kwargs: dict[str, Any] = {}
    for name, value in values.items():
        kind, _ = _strip_optional(hints[name])
        if dataclasses.is_dataclass(kind) and isinstance(value, Mapping):
            value = build(kind, value, where=f"{where}: {name}", algo_configs=algo_configs)
        elif name == ALGO_FIELD and kind is Any and isinstance(value, Mapping):
            configs = algo_configs if algo_configs is not None else algo_config_types()
            algo = str(values.get("algo", _default(names["algo"]) if "algo" in names else "sac"))
            if algo not in configs:
                raise MotorsynergyError(f"no config type known for algorithm {algo!r}", where=where,
                                        fix=f"use one of {sorted(configs)}")
            target = configs[algo]
            allowed = {f.name for f in dataclasses.fields(target)}
            bad = [k for k in value if k not in allowed]
            if bad:
                owners = [a for a, c in configs.items() if bad[0] in {f.name for f in dataclasses.fields(c)}]
                close = difflib.get_close_matches(bad[0], sorted(allowed), n=3, cutoff=0.5)
                hint = (f"{bad[0]} is a field of {', '.join(owners)}, not of {algo}" if owners
                        else f"did you mean {' or '.join(map(repr, close))}?" if close else "")
                raise MotorsynergyError(
                    f"unknown {algo} config field {bad[0]!r}" + (f"; {hint}" if hint else ""),
                    where=f"{where}: algo_config", fix=f"use the fields {sorted(allowed)}")
            value = build(target, value, where=f"{where}: algo_config", algo_configs=configs)
        elif isinstance(value, list) and (typing.get_origin(kind) is tuple or kind is tuple):
            value = tuple(value)
        kwargs[name] = value
    return cls(**kwargs)
