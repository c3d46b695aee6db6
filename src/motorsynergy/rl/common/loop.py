"""The training loop: N seeds of one algorithm on one env, epoch by epoch, resumable.

A short loop over parts that each have one job (read them in this order):

* :class:`~motorsynergy.rl.common.collector.Collector` steps the envs into the replay buffer and calls the
  learner once per env step (or once per K steps: ``updates_per_call``);
* :class:`~motorsynergy.rl.common.seeds.SeedBatch` holds the seeds' learner states and the jitted
  update/act/eval functions (vmapped or looped over the seeds);
* :mod:`~motorsynergy.rl.common.checkpointing` saves and restores everything the future depends on;
* :class:`~motorsynergy.rl.common.runrecord.RunRecord` writes each seed's ``run.json`` and its history;
* :class:`~motorsynergy.rl.common.interrupt.Interruptible` turns Ctrl-C / SIGTERM into "finish the epoch,
  checkpoint, stop".

One epoch: (a warm-up of uniform random actions if the buffer is empty), ``epoch_length`` learning steps,
a finiteness check of the losses and parameters, the evaluation episodes, one ``progress.csv`` row per seed,
and a checkpoint on the grid. Every reset is seeded from ``(seed, stream, episode counter)``, training
episodes end at the end of each call, and a checkpoint holds the learner (its key included), the host
generators and counters and, with ``save_buffer``, the buffer: a resumed run replays an uninterrupted
one bit for bit on the CPU.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import folder_lock
from motorsynergy.rl.common import checkpointing
from motorsynergy.rl.common.buffer import Batch, unpack_batch
from motorsynergy.rl.common.checkpoint import list_checkpoints, versions
from motorsynergy.rl.common.collector import TRAIN_STREAM, Collector
from motorsynergy.rl.common.config import TrainConfig, config_to_dict
from motorsynergy.rl.common.device_buffer import make_buffer
from motorsynergy.rl.common.envs import EnvShape, describe_env, env_metadata, make_env
from motorsynergy.rl.common.evaluate import EVAL_INFO_TERMS
from motorsynergy.rl.common.evaluate import evaluate as evaluate_seeds
from motorsynergy.rl.common.flatstate import FlatLayout, flat_functions
from motorsynergy.rl.common.hoststate import HostState
from motorsynergy.rl.common.interrupt import Interruptible
from motorsynergy.rl.common.progress_csv import ProgressLog
from motorsynergy.rl.common.provenance import code_provenance, command_line
from motorsynergy.rl.common.rundef import check_env_kwargs, check_resume
from motorsynergy.rl.common.runrecord import RunRecord
from motorsynergy.rl.common.seeds import SeedBatch, VmappedSeeds, seed_batch
from motorsynergy.rl.registry import Algorithm, get_algorithm
from motorsynergy.rundata import run_dir

__all__ = ["TRAIN_STREAM", "Trainer", "train"]

ProgressFn = Callable[[int, dict[str, Any]], None]
#: ``checkpoint_fn(epoch, checkpoint_dirs)``: called after each checkpoint is written (one dir per seed).
CheckpointFn = Callable[[int, list[Path]], None]
#: Floor of a measured duration (s) when dividing by it.
_MIN_SECONDS = 1e-9


def _host_field(name: str) -> property:
    """A Trainer attribute that is the field ``name`` of its :class:`HostState`."""
    return property(lambda self: getattr(self.host, name), lambda self, value: setattr(self.host, name, value),
                    doc=f"``self.host.{name}``")


def learner_functions(algorithm: Algorithm, algo_config: Any, obs_dim: int, act_dim: int) -> dict[str, Callable]:
    """The per-seed functions a :class:`SeedBatch` jits, built from the algorithm's pure parts.

    ``step_one``: one update on a packed batch, then the next exploration action (keys split inside, from
    the state's key); ``step_many_one``: K updates scanned over packed batches with a leading K axis, then
    the next action; ``act_one``: an exploration action; ``eval_one``: deterministic actions from the
    policy's parameters (``policy_of(state)``); ``update``: the algorithm's own ``(state, Batch, key)``.

    A packed batch is the replay buffer's rows ``(batch, width)``, split here into a :class:`Batch`; the
    metrics leave as one vector in sorted name order (:func:`metric_vector`). Both keep a call to few
    device buffers (module docstring of :mod:`motorsynergy.rl.common.seeds`).
    """
    update = algorithm.make_update(algo_config, act_dim)
    explore = algorithm.make_explore(algo_config, act_dim)
    policy_apply, _ = algorithm.make_policy_apply(algo_config, act_dim)
    field = algorithm.policy_field

    def batch_of(packed: jax.Array) -> Batch:
        return unpack_batch(packed, obs_dim, act_dim)

    def step_one(state: Any, packed: jax.Array, obs: jax.Array) -> tuple[Any, jax.Array, jax.Array]:
        key, k_update, k_act = jax.random.split(state.key, 3)
        state, metrics = update(state.replace(key=key), batch_of(packed), k_update)
        return state, metric_vector(metrics), explore(state, obs[None], k_act)[0]

    def step_many_one(state: Any, packed: jax.Array, obs: jax.Array) -> tuple[Any, jax.Array, jax.Array]:
        def one(state: Any, rows: jax.Array) -> tuple[Any, jax.Array]:
            key, k_update = jax.random.split(state.key)
            state, metrics = update(state.replace(key=key), batch_of(rows), k_update)
            return state, metric_vector(metrics)

        state, metrics = jax.lax.scan(one, state, packed)
        key, k_act = jax.random.split(state.key)
        state = state.replace(key=key)
        return state, metrics, explore(state, obs[None], k_act)[0]

    def act_one(state: Any, obs: jax.Array) -> tuple[Any, jax.Array]:
        key, k_act = jax.random.split(state.key)
        state = state.replace(key=key)
        return state, explore(state, obs[None], k_act)[0]

    return {"step_one": step_one, "step_many_one": step_many_one, "act_one": act_one, "eval_one": policy_apply,
            "policy_of": lambda state: getattr(state, field), "update": update}


def metric_names(metrics: dict[str, Any]) -> list[str]:
    """The columns of :func:`metric_vector`, in order: the update's metric names, sorted."""
    return sorted(metrics)


def metric_vector(metrics: dict[str, jax.Array]) -> jax.Array:
    """An update's scalar metrics as one vector, columns :func:`metric_names` (one output buffer, not one each)."""
    return jnp.stack([metrics[name] for name in metric_names(metrics)])


class Trainer:
    """One training command: ``len(config.seeds)`` independent agents stepped in lock-step.

    Parameters
    ----------
    config : TrainConfig
        What to train; ``config.resume`` continues from the last checkpoint all seeds share.
    eval_terms : (progress.csv column, info key) pairs the evaluation sums per episode (default: the
        papers' P and E, :data:`~motorsynergy.rl.common.evaluate.EVAL_INFO_TERMS`)
    """

    def __init__(self, config: TrainConfig, eval_terms: Sequence[tuple[str, str]] = EVAL_INFO_TERMS) -> None:
        self.algorithm: Algorithm = get_algorithm(config.algo)
        algo_config = config.algo_config if config.algo_config is not None else self.algorithm.config_type()
        if not isinstance(algo_config, self.algorithm.config_type):
            raise MotorsynergyError(
                f"algo_config is a {type(algo_config).__name__}, expected {self.algorithm.config_type.__name__}",
                where="training config", fix=f"build it with the {config.algo} config factory")
        # one source of truth for the warm-up: TrainConfig.warmup_steps, when given, replaces the
        # algorithm default everywhere it is recorded (config, algo_config, checkpoints)
        self.warmup_steps = algo_config.warmup_steps if config.warmup_steps is None else config.warmup_steps
        algo_config = dataclasses.replace(algo_config, warmup_steps=self.warmup_steps)
        self.config = config = dataclasses.replace(config, algo_config=algo_config, warmup_steps=self.warmup_steps)
        self.algo_config = algo_config
        self.seeds = tuple(int(s) for s in config.seeds)
        self.runs = [run_dir(config.results, config.experiment, config.env_id, config.algo, s) for s in self.seeds]
        # envs (host); a throwaway env is reset and stepped once first, so bad env kwargs fail here, clearly
        check_env_kwargs(config.env_id, config.env_kwargs, make_env).close()
        self.envs = [make_env(config.env_id, config.env_kwargs) for _ in self.seeds]
        self.eval_envs = [[make_env(config.env_id, config.env_kwargs) for _ in range(config.eval_episodes)]
                          for _ in self.seeds]
        self.spec: EnvShape = describe_env(self.envs[0])
        #: run.json entries taken from the env's ``task_info`` (``envs.RECORDED_TASK_INFO``).
        self.env_metadata = env_metadata(self.envs[0])
        self.eval_terms = tuple(eval_terms)
        self.buffer = make_buffer(config.buffer_device, len(self.seeds), config.buffer_size, self.spec.obs_dim,
                                  self.spec.act_dim)
        self.host = HostState.fresh(self.seeds)  # counters and generators: saved and restored as one
        self.collector = Collector(self.envs, self.spec, self.buffer, self.host, config.batch_size,
                                   config.updates_per_call)
        # learner (device): one state per seed, or the states stacked on a leading axis (vmap)
        init = self.algorithm.init_state
        obs_dim, act_dim = self.spec.obs_dim, self.spec.act_dim
        states = [init(algo_config, obs_dim, act_dim, jax.random.PRNGKey(s)) for s in self.seeds]
        self._template = states[0]
        functions = learner_functions(self.algorithm, algo_config, obs_dim, act_dim)
        layout = FlatLayout(states[0]) if config.learner_state == "flat" else None
        if layout is not None:
            functions = flat_functions(layout, functions)
        self.seed_batch: SeedBatch = seed_batch(config.seed_batching)(
            len(self.seeds), functions["step_one"], functions["act_one"], functions["eval_one"],
            functions["step_many_one"], functions["policy_of"], layout)
        self.seed_batch.set_states(states)
        self.metric_names = self._metric_names(functions["update"])
        self.logs = [ProgressLog(run / "progress.csv", self.metric_names) for run in self.runs]
        self.record = RunRecord(self.runs, self._describe)
        self._resume_changes: dict[str, dict[str, Any]] = {}  # overrides applied on this resume
        self.buffer_restored: bool | None = None

    def _metric_names(self, update: Callable) -> list[str]:
        dummy = Batch(*(np.zeros((1, *shape), np.float32) for shape in (
            (self.spec.obs_dim,), (self.spec.act_dim,), (), (self.spec.obs_dim,), ())))
        return metric_names(jax.eval_shape(update, self._template, dummy, jax.random.PRNGKey(0))[1])

    # -- host state (HostState) ---------------------------------------------------------------
    epoch = _host_field("epoch")
    env_steps = _host_field("env_steps")
    train_steps = _host_field("train_steps")
    wall_time_s = _host_field("wall_time_s")
    episodes = _host_field("episodes")
    rngs = _host_field("rngs")

    # -- seeds (seeds.SeedBatch: vmapped or looped, decided once) -------------------------------
    step_fn = property(lambda self: self.seed_batch.step_fn)
    act_fn = property(lambda self: self.seed_batch.act_fn)
    eval_fn = property(lambda self: self.seed_batch.eval_fn)
    vmapped = property(lambda self: isinstance(self.seed_batch, VmappedSeeds))

    def states(self) -> list[Any]:
        """The learner state of each seed (host copies)."""
        return self.seed_batch.states()

    # -- what the run is (run.json, checkpoint meta) ----------------------------------------------
    def _describe(self, k: int) -> dict[str, Any]:
        """Seed ``k``'s run.json entries besides status and history (:class:`RunRecord`)."""
        cfg = config_to_dict(self.config)
        cfg["algo_config"] = config_to_dict(self.algo_config)
        deviations = ({"updates_per_call": self.config.updates_per_call}
                      if self.config.updates_per_call != 1 else {})
        return {
            "env_id": self.config.env_id, "env_kwargs": dict(self.config.env_kwargs), "algo": self.config.algo,
            "seed": self.seeds[k], **self.env_metadata,
            "name": self.config.name, "experiment": self.config.experiment, "config": cfg,
            "algo_config": cfg["algo_config"], "warmup_steps": self.warmup_steps,
            "deviations": deviations, "seeds_in_process": list(self.seeds), "seeds_vmapped": self.vmapped,
            "versions": versions(),
            "epoch": self.epoch, "env_steps": self.env_steps, "train_steps": self.train_steps,
            "wall_time_s": self.wall_time_s, "provenance": {"command": command_line(), **code_provenance()},
        }

    def _checkpoint_meta(self, k: int) -> dict[str, Any]:
        train = {"batch_size": self.config.batch_size, "buffer_size": self.config.buffer_size,
                 "epoch_length": self.config.epoch_length, "warmup_steps": self.warmup_steps,
                 "eval_episodes": self.config.eval_episodes}
        if self.config.updates_per_call != 1:  # recorded only when it deviates (older checkpoints lack it)
            train["updates_per_call"] = self.config.updates_per_call
        return {
            "algo": self.config.algo, "env_id": self.config.env_id, "env_kwargs": dict(self.config.env_kwargs),
            "obs_dim": self.spec.obs_dim, "act_dim": self.spec.act_dim,
            "action_low": list(self.spec.action_low), "action_high": list(self.spec.action_high),
            "algo_config": config_to_dict(self.algo_config), "seed": self.seeds[k], "train": train,
            **self.host.to_meta(k), "has_buffer": self.config.save_buffer,
            "versions": versions(), "provenance": code_provenance(),
        }

    # -- checkpoints ---------------------------------------------------------------------------
    def save_checkpoint(self) -> list[Path]:
        """Write checkpoint ``self.epoch`` for every seed (each folder atomically)."""
        cfg = self.config
        return checkpointing.save_all(self.runs, self.epoch, self.states(), self.algorithm.policy_field,
                                      [self._checkpoint_meta(k) for k in range(len(self.runs))],
                                      self.buffer if cfg.save_buffer else None,
                                      keep_latest_buffer_only=cfg.buffer_retention == "latest")

    def restore(self) -> bool:
        """Load the newest checkpoint every seed has (refusing a changed definition); False when none."""
        def check(meta: dict[str, Any], folder: Path) -> None:
            self._resume_changes = check_resume(meta, self._checkpoint_meta(0), self.config.overrides, str(folder))

        found = checkpointing.load_latest(self.runs, self._template, check)
        if found is None:
            return False
        self.buffer_restored = found.buffer is not None
        if found.buffer is None:
            print(f"motorsynergy train: warning: resuming {self.runs[0].parent} at epoch {found.epoch} without "
                  "its replay buffer (the checkpoint has none): the buffer is refilled with a fresh warm-up, so "
                  "results will differ from an uninterrupted run; use --save-latest-buffer for exact resume "
                  "(recorded in run.json history as buffer_restored: false)", file=sys.stderr, flush=True)
        else:
            self.buffer.load_state_arrays(found.buffer, where=str(found.folders[0] / "buffer.npz"))
        self.seed_batch.set_states([jax.tree.map(jnp.asarray, x) for x in found.learners])
        self.host.restore(found.epoch, found.metas)
        for log in self.logs:
            log.keep_until(found.epoch)
        return True

    # -- the loop ------------------------------------------------------------------------------
    def run(self, progress_fn: ProgressFn | None = None, checkpoint_fn: CheckpointFn | None = None) -> list[Path]:
        """Train to ``config.epochs``; return the run folders (one per seed).

        Every run folder is locked (:func:`motorsynergy.fileio.folder_lock`) for the whole call, so a
        second command on the same run fails at once, naming this one.
        """
        with contextlib.ExitStack() as locks:
            for run in self.runs:
                locks.enter_context(folder_lock(run, what=f"run {run}"))
            return self._run_locked(progress_fn, checkpoint_fn)

    def _run_locked(self, progress_fn: ProgressFn | None, checkpoint_fn: CheckpointFn | None) -> list[Path]:
        cfg = self.config
        self.record.load()
        resumed = False
        if cfg.resume:
            resumed = self.restore()
        else:
            self.record.check_fresh()
        if self.epoch >= cfg.epochs:
            self.record.write("complete", self.epoch)
            return self.runs
        self.record.open_segment(event="resume" if resumed else "start", epoch=self.epoch,
                                 target_epochs=cfg.epochs, overrides=self._resume_changes,
                                 buffer_restored=self.buffer_restored if resumed else None,
                                 seeds_vmapped=self.vmapped,  # per segment: a resume may switch it
                                 learner_state=cfg.learner_state)
        self.record.write("running", self.epoch, resumed_from_epoch=self.epoch if resumed else None)
        try:
            with Interruptible("motorsynergy train") as stop:
                while self.epoch < cfg.epochs:
                    self._epoch(progress_fn)
                    final = self.epoch == cfg.epochs
                    if final or self.epoch % cfg.checkpoint_every == 0 or stop.requested:
                        written = self.save_checkpoint()
                        if checkpoint_fn is not None and not stop.requested:
                            checkpoint_fn(self.epoch, written)
                    if stop.requested and not final:
                        raise KeyboardInterrupt(f"interrupted; resumable checkpoint written at epoch {self.epoch}")
        except KeyboardInterrupt:
            with contextlib.suppress(MotorsynergyError):  # a full disk must not hide the interrupt
                self.record.write("interrupted", self.epoch)
            raise
        except Exception as exc:
            # record the failure where possible; when run.json itself cannot be written (full disk), the
            # first error is the one reported, and the next --resume rewrites the status
            with contextlib.suppress(MotorsynergyError):
                self.record.write("failed", self.epoch, error=f"{type(exc).__name__}: {exc}")
            raise
        self.record.write("complete", self.epoch)
        return self.runs

    def _epoch(self, progress_fn: ProgressFn | None) -> None:
        cfg = self.config
        t0 = time.perf_counter()
        if self.buffer.size == 0 and self.warmup_steps > 0:  # fresh run, or resumed without a saved buffer
            self.collector.warmup(self.warmup_steps)
        t_train = time.perf_counter()
        returns, call_metrics = self.collector.learn(cfg.epoch_length, self.seed_batch)
        metrics = self.seed_batch.stack_metrics(call_metrics, self.metric_names, blocks=cfg.updates_per_call > 1)
        t_eval = time.perf_counter()
        self._check_finite(metrics)
        self.epoch += 1
        evals = self.evaluate()
        t_end = time.perf_counter()
        self.wall_time_s += t_end - t0
        sps = cfg.epoch_length / max(t_eval - t_train, _MIN_SECONDS)
        per_seed: list[dict[str, Any]] = []
        for k, log in enumerate(self.logs):
            row: dict[str, Any] = {
                "epoch": self.epoch, "env_steps": self.env_steps, "train_steps": self.train_steps,
                "wall_time_s": self.wall_time_s, "time/epoch_s": t_end - t0, "time/eval_s": t_end - t_eval,
                "train/sps": sps, "train/return": float(np.mean(returns[k])) if returns[k] else math.nan,
                "train/episodes": len(returns[k]), **evals[k],
            }
            for name, values in metrics.items():
                col = values[:, k]
                row[f"train/{name}"] = float(np.nanmean(col)) if np.isfinite(col).any() else math.nan
            log.append(row)
            per_seed.append({**row, "seed": self.seeds[k], "run": str(self.runs[k])})
        if progress_fn is not None:
            progress_fn(self.env_steps, progress_metrics(per_seed, cfg.epochs))

    def evaluate(self) -> list[dict[str, float]]:
        """Deterministic episodes on the eval envs (:func:`motorsynergy.rl.common.evaluate.evaluate`)."""
        return evaluate_seeds(self.eval_envs, self.seed_batch.eval_actions, self.seeds, self.epoch,
                              self.config.epoch_length, self.spec, self.eval_terms)

    def _check_finite(self, metrics: dict[str, np.ndarray]) -> None:
        """Stop on a non-finite loss or parameter, naming the seed, epoch and step.

        Metrics in ``Algorithm.sparse_metrics`` are NaN on steps that skip that update
        (standard TD3's delayed actor); for them only infinities count.
        """
        states = self.states()
        for k, seed in enumerate(self.seeds):
            problem = None
            for name, values in metrics.items():
                col = values[:, k]
                bad = np.isinf(col) if name in self.algorithm.sparse_metrics else ~np.isfinite(col)
                if bad.any():
                    problem = f"non-finite {name} at epoch {self.epoch + 1}, step {int(np.argmax(bad))}"
                    break
            if problem is None and not all(np.all(np.isfinite(x)) for x in jax.tree.leaves(states[k])
                                           if np.issubdtype(x.dtype, np.floating)):
                problem = f"non-finite parameters after epoch {self.epoch + 1}"
            if problem is not None:
                done = list_checkpoints(self.runs[k])
                last = str(done[-1][1]) if done else "none (no checkpoint yet)"
                raise MotorsynergyError(
                    f"{problem} of seed {seed}; training stopped, last good checkpoint kept: {last}",
                    where=str(self.runs[k]),
                    fix="check the env's rewards for NaN/inf, or resume from that checkpoint with lower "
                    "learning rates: motorsynergy train ... --resume --override lr=1e-4")


def progress_metrics(per_seed: list[dict[str, Any]], epochs: int) -> dict[str, Any]:
    """What ``progress_fn`` receives: every progress.csv column averaged over the seeds, and the rows.

    ``train/sps`` is the total over the seeds (env steps per second of the process);
    ``per_seed`` holds each seed's full row plus ``seed`` and ``run`` (its folder).
    """
    columns = [k for k, v in per_seed[0].items() if isinstance(v, int | float) and k not in ("seed",)]
    out: dict[str, Any] = {}
    for key in columns:
        values = np.array([float(r[key]) for r in per_seed])
        out[key] = float(np.nanmean(values)) if np.isfinite(values).any() else math.nan
    for key in ("epoch", "env_steps", "train_steps"):
        out[key] = int(per_seed[0][key])
    out["train/sps"] = float(sum(float(r["train/sps"]) for r in per_seed))
    out["epochs"] = int(epochs)
    out["per_seed"] = per_seed
    return out


def train(
    config: TrainConfig, progress_fn: ProgressFn | None = None, checkpoint_fn: CheckpointFn | None = None
) -> list[Path]:
    """Train ``config`` (all its seeds in one process); return the run folders, one per seed.

    ``progress_fn(env_steps, metrics)`` is called after each epoch with every ``progress.csv``
    column averaged over the seeds (``train/sps``: all seeds together), ``epochs``, and
    ``per_seed``: each seed's full row with its ``seed`` and ``run`` folder
    (:func:`progress_metrics`). ``checkpoint_fn(epoch, checkpoint_dirs)`` is called after each checkpoint
    is written (not after the one an interruption writes), in this process (e.g. live synergy metrics).
    """
    return Trainer(dataclasses.replace(config)).run(progress_fn, checkpoint_fn)
