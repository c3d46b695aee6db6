"""The training-run configuration: what to train, for how long, where to write it.

The algorithm's own hyper-parameters live in its config dataclass (``SACConfig``,
``TD3Config``), held here as ``algo_config``. Every config is frozen and validated
in ``__post_init__``; build one with :func:`default_config` (a fresh object each call)
and change it with :func:`dataclasses.replace`.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any, Literal

from motorsynergy.errors import MotorsynergyError

__all__ = ["LEARNER_STATES", "MATMUL_DTYPES", "LearnerState", "TrainConfig", "check_field_types", "check_hidden",
           "check_matmul_dtype", "check_positive", "config_to_dict", "default_config", "flag_of",
           "type_description", "value_has_type"]

#: Allowed ``matmul_dtype`` values of the learners' configs (see ``rl/common/networks.py``).
MATMUL_DTYPES = ("float32", "bfloat16")

LearnerState = Literal["leaves", "flat"]
"""The layouts of ``TrainConfig.learner_state``."""
#: The same, for the command-line options that pass a layout on (``reproduce``, ``plan``, a plan's worker).
LEARNER_STATES: tuple[str, ...] = typing.get_args(LearnerState)


def flag_of(name: str, prefix: str = "--") -> str:
    """The command-line flag of a config field: ``flag_of("batch_size")`` -> ``"--batch-size"``."""
    return prefix + name.replace("_", "-")


def value_has_type(value: Any, hint: Any) -> bool:
    """Whether ``value`` fits the annotation ``hint`` (a whole number for int, never a bool for a number)."""
    import numbers
    import types
    import typing

    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any:
        return True
    if origin in (typing.Union, types.UnionType):
        return any(value_has_type(value, a) for a in args)
    if hint is type(None):
        return value is None
    if origin is Literal:
        return value in args
    if hint is bool:
        return isinstance(value, bool | _numpy_bool())
    if hint is int:
        return isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if hint is float:
        return isinstance(value, numbers.Real) and not isinstance(value, bool) and value == value * 1.0
    if hint is str:
        return isinstance(value, str)
    if origin is tuple:
        if not isinstance(value, tuple | list):
            return False
        if len(args) == 2 and args[1] is Ellipsis:
            return all(value_has_type(v, args[0]) for v in value)
        return len(args) == len(value) and all(value_has_type(v, a) for v, a in zip(value, args, strict=True))
    if origin is dict or hint is dict:
        return isinstance(value, dict)
    return True  # a type this check does not know: left to the config's own validation


def _numpy_bool() -> type:
    import numpy as np

    return np.bool_


def type_description(hint: Any) -> str:
    import typing

    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    if origin is tuple:
        plural = {int: "whole numbers", float: "numbers", str: "strings"}
        return f"a list of {plural.get(args[0], 'values')}" if args and args[-1] is Ellipsis else "a list"
    names = {int: "a whole number", float: "a number", bool: "true or false", str: "a string", dict: "a table"}
    if args and origin is not None:
        return " or ".join(type_description(a) if a is not type(None) else "null" for a in args)
    return names.get(hint, getattr(hint, "__name__", str(hint)))


def check_field_types(config: Any, where: str, flag_prefix: str = "--") -> None:
    """Refuse a field whose value does not have its annotated type, naming the field and the expected type.

    Why: Python does not check dataclass annotations, so ``epochs = 1.5`` (a file or a plan) or
    ``hidden = "64"`` would otherwise train something else than asked (2 epochs, a (6, 4) network).
    """
    import typing

    hints = typing.get_type_hints(type(config))
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        hint = hints.get(f.name, Any)
        if not value_has_type(value, hint):
            raise MotorsynergyError(f"{f.name} must be {type_description(hint)}, got {value!r}", where=where,
                                    fix=f"give {flag_of(f.name, flag_prefix)} {type_description(hint)}")


def check_positive(where: str, flag_prefix: str = "--", **values: float) -> None:
    """Raise :class:`MotorsynergyError` for the first value that is not > 0, naming its flag.

    ``flag_prefix``: ``"--"`` for the training config, ``"--algo-config."`` for an algorithm's.
    """
    for name, value in values.items():
        if not value > 0:
            raise MotorsynergyError(f"{name} must be > 0, got {value!r}", where=where,
                                    fix=f"pass a positive {flag_of(name, flag_prefix)}")


def check_hidden(where: str, hidden: Any) -> tuple[int, ...]:
    """The hidden widths of an MLP as a tuple of ints; raise unless there is at least one and all are > 0."""
    widths = tuple(int(h) for h in hidden)
    if not widths or any(h <= 0 for h in widths):
        raise MotorsynergyError(f"hidden must be positive widths, got {widths}", where=where,
                                fix="e.g. --hidden 256 256")
    return widths


def check_matmul_dtype(where: str, value: str) -> str:
    """``value`` if it is one of :data:`MATMUL_DTYPES`, else a clear error."""
    if value not in MATMUL_DTYPES:
        raise MotorsynergyError(f"matmul_dtype must be one of {MATMUL_DTYPES}, got {value!r}", where=where,
                                fix="use --matmul-dtype float32 (default) or bfloat16")
    return value


@dataclass(frozen=True)
class TrainConfig:
    """One training command: env, algorithm, seeds, schedule, outputs."""

    env_id: str = "HalfCheetah-v5"
    """Environment id: a motorsynergy id (motorsynergy envs lists them), a family name such as HalfCheetah
    (with env_kwargs like joints), or a Gymnasium id."""
    algo: str = "sac"
    """Registered algorithm: sac, td3, or one registered as in docs/algorithms.md."""
    algo_config: Any = None
    """The algorithm's frozen config; ``None`` means that algorithm's ``default_config()``."""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """Keyword overrides passed to the env constructor (a JSON object on the command line)."""
    seeds: tuple[int, ...] = (1,)
    """Seeds to train; several seeds train in one process (see seed_batching)."""
    epochs: int = 3000
    """Number of epochs (reference ``--total_epoch``)."""
    epoch_length: int = 1000
    """Env steps (= gradient steps) per epoch; also the longest training episode (reference max_path_length)."""
    batch_size: int = 256
    """Transitions per gradient step, drawn uniformly with replacement from the buffer."""
    updates_per_call: int = 1
    """K: env steps taken with one policy, then their K updates in one scanned learner call. 1 is the papers'
    algorithm (one update after each env step, the next action from the updated policy); K > 1 is a declared
    deviation that saves per-call overhead on small networks and accelerators (recorded in run.json; its effect
    on learning is measured in docs/benchmarks.md)."""
    buffer_size: int = 1_000_000
    """Replay capacity (FIFO ring)."""
    buffer_device: Literal["auto", "host", "device"] = "auto"
    """Where the replay ring lives: ``"host"`` (numpy; batches copied to the learner each step), ``"device"``
    (the accelerator: one transition in and the batch indices per step, gathered there), or ``"auto"`` (host on
    a CPU, device elsewhere). The batches, hence the numbers, are the same either way."""
    warmup_steps: int | None = None
    """Uniform-random env steps before the first epoch; ``None``: the algorithm's default (SAC 1000, TD3 10000)."""
    eval_episodes: int = 3
    """Deterministic evaluation episodes after each epoch (0 disables evaluation)."""
    checkpoint_every: int = 100
    """Epochs between checkpoints; the final epoch is always checkpointed."""
    save_buffer: bool = False
    """Store the replay buffer in each checkpoint, which makes ``resume`` bit-exact (costs disk)."""
    buffer_retention: Literal["all", "latest"] = "all"
    """With ``save_buffer``: ``"all"`` keeps every checkpoint's buffer; ``"latest"`` keeps only the newest
    complete checkpoint's (older ones lose ``buffer.npz`` once a newer checkpoint is complete; policy and
    learner of every checkpoint stay), so exact resume costs the disk of one buffer."""
    overrides: tuple[str, ...] = ()
    """Dotted run-definition keys (``algo_config.actor_lr``, ``env_kwargs.<name>``, ``train.batch_size``)
    that this command may change on resume; set by ``--override KEY=VALUE`` and recorded in run.json."""
    results: str = "results"
    """Root folder of all runs."""
    experiment: str = "default"
    """Experiment folder under ``results``."""
    name: str | None = None
    """Free label stored in ``run.json`` (the reference ``--exp-name``, e.g. ``HC_E0_r1``)."""
    seed_batching: Literal["auto", "vmap", "loop"] = "auto"
    """How several seeds share one process: ``"vmap"`` (``jax.vmap`` over the stacked learner states;
    fastest on a GPU, but XLA's vectorised transcendental functions make the seeds differ from their
    single-seed runs in the last float bits), ``"loop"`` (one compiled update called per seed; each
    seed bit-equal to its single-seed run; about as fast as vmap on a CPU, where the update is
    arithmetic-bound), or ``"auto"`` (``"loop"`` on CPU, ``"vmap"`` elsewhere)."""
    learner_state: LearnerState = "leaves"
    """How the learning call holds each seed's learner state: ``"leaves"`` (one device buffer per array, 74
    for SAC; the papers' numbers of every earlier version) or ``"flat"`` (one buffer per dtype, sliced inside
    the call: 1.3-1.6x the env steps/s of a 64x64 training loop on a CPU, nothing at 256x256, but XLA fuses
    the update differently and the numbers move by one ulp, then diverge as another seed would;
    docs/benchmarks.md, section 16). Recorded in run.json; checkpoints are the same either way, so a resume
    may switch it."""
    resume: bool = False
    """Continue from the last complete checkpoint of every seed instead of refusing an existing run."""

    def __post_init__(self) -> None:
        where = "training config"
        check_field_types(self, where)
        check_positive(
            where,
            epochs=self.epochs,
            epoch_length=self.epoch_length,
            batch_size=self.batch_size,
            updates_per_call=self.updates_per_call,
            buffer_size=self.buffer_size,
            checkpoint_every=self.checkpoint_every,
        )
        if not self.seeds:
            raise MotorsynergyError("seeds is empty", where=where, fix="pass at least one seed, e.g. --seeds 1")
        if len(set(self.seeds)) != len(self.seeds):
            raise MotorsynergyError(f"seeds repeat: {list(self.seeds)}", where=where, fix="list each seed once")
        if any(int(s) != s or s < 0 for s in self.seeds):
            raise MotorsynergyError(f"seeds must be integers >= 0, got {list(self.seeds)}", where=where)
        if self.seed_batching not in ("auto", "vmap", "loop"):
            raise MotorsynergyError(f"seed_batching must be auto, vmap or loop, got {self.seed_batching!r}",
                                    where=where, fix="--seed-batching auto")
        if self.buffer_retention not in ("all", "latest"):
            raise MotorsynergyError(f"buffer_retention must be 'all' or 'latest', got {self.buffer_retention!r}",
                                    where=where, fix="use --save-buffer (all) or --save-latest-buffer")
        if self.warmup_steps is not None and self.warmup_steps < 0:
            raise MotorsynergyError(f"warmup_steps must be >= 0, got {self.warmup_steps}", where=where)
        if self.eval_episodes < 0:
            raise MotorsynergyError(f"eval_episodes must be >= 0, got {self.eval_episodes}", where=where)
        if self.batch_size > self.buffer_size:
            raise MotorsynergyError(
                f"batch_size {self.batch_size} exceeds buffer_size {self.buffer_size}",
                where=where,
                fix="raise --buffer-size or lower --batch-size",
            )


def default_config(**overrides: Any) -> TrainConfig:
    """A fresh :class:`TrainConfig` with the reference defaults, changed by ``overrides``."""
    return TrainConfig(**overrides)


def config_to_dict(config: Any) -> dict[str, Any]:
    """A JSON-ready dict of a (nested) config dataclass."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            value = config_to_dict(value)
        elif isinstance(value, tuple):
            value = list(value)
        out[f.name] = value
    return out
