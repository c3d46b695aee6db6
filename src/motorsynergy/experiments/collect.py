"""The collect stage: rollouts of every (selected) checkpoint of a run, skipping those already collected.

For each checkpoint ``checkpoints/<epoch>/`` the output is ``rollouts/<epoch>.npz``.
It is skipped when the run's manifest records it with the current fingerprint
(collection config, checkpoint contents, code version) and its checksum still
matches; otherwise the reason is reported (missing, truncated or corrupt, stale)
and it is collected again. Envs are built once per run and reused for every
checkpoint (each episode is reset with its seed, so reuse changes nothing).
The current files are reported first, so the progress line's time left counts only the
checkpoints still to collect.

Only the checkpoint *grid* is collected by default: every ``checkpoint_every``-th epoch plus the
final one (from ``run.json``). An interruption writes an extra resume checkpoint at the epoch it
stopped in (say 3 on a grid of 2); it is kept for resuming but not analysed, so every seed's
synergy table covers the same checkpoints. ``all_checkpoints=True`` (``--all-checkpoints``)
takes them all. Each rollout file records its run (``source``), which the analysis checks.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.manifest import Manifest, checkpoint_signature, fingerprint
from motorsynergy.experiments.progress import Progress
from motorsynergy.fileio import folder_lock
from motorsynergy.rollouts import CollectConfig, collect_policy, make_env
from motorsynergy.rollouts.collect import COLLECT_FORMAT
from motorsynergy.rundata import read_run_json, rollout_path, save_rollouts

__all__ = ["CollectReport", "collect_ready", "collect_run", "grid_checkpoints", "run_label", "select_checkpoints"]


@dataclass
class CollectReport:
    """What one :func:`collect_run` call did, by epoch."""

    collected: list[int] = field(default_factory=list)
    skipped: list[int] = field(default_factory=list)
    redone: dict[int, str] = field(default_factory=dict)
    """epoch -> why its existing file was not used (corrupt, stale, no record)."""


def run_label(run: str | os.PathLike[str]) -> str:
    """``<env-id>/<algo>/seed-<k>``: the last three parts of a run folder."""
    return "/".join(Path(run).parts[-3:])


def select_checkpoints(
    checkpoints: Sequence[tuple[int, Path]], every: int = 1, epochs: Sequence[int] | None = None
) -> list[tuple[int, Path]]:
    """Checkpoints whose epoch is a multiple of ``every`` (reference ``--step``), or exactly ``epochs``.

    >>> from pathlib import Path
    >>> [e for e, _ in select_checkpoints([(e, Path(str(e))) for e in (5, 10, 15, 20, 21)], every=10)]
    [10, 20]
    """
    if int(every) < 1:
        raise MotorsynergyError(
            f"every must be >= 1, got {every}", where="--every", fix="use 1 for all checkpoints"
        )
    if epochs is not None:
        have = {e for e, _ in checkpoints}
        missing = sorted(set(epochs) - have)
        if missing:
            raise MotorsynergyError(
                f"no complete checkpoint for epochs {missing}; found {sorted(have)}",
                where="epochs",
                fix="train further or pick epochs that exist",
            )
        return [(e, p) for e, p in checkpoints if e in set(epochs)]
    return [(e, p) for e, p in checkpoints if e % int(every) == 0]


def grid_checkpoints(
    checkpoints: Sequence[tuple[int, Path]], run: str | os.PathLike[str]
) -> list[tuple[int, Path]]:
    """The checkpoints on the run's grid: epoch % checkpoint_every == 0, or the final epoch.

    The grid comes from ``run.json``'s ``config`` (``checkpoint_every``, ``epochs``); runs without
    one (imported data) keep every checkpoint.

    >>> import json, tempfile
    >>> run = Path(tempfile.mkdtemp()) / "seed-1"; run.mkdir()
    >>> _ = (run / "run.json").write_text(json.dumps({"env_id": "E", "algo": "sac", "seed": 1,
    ...     "status": "complete", "config": {"checkpoint_every": 2, "epochs": 7}}))
    >>> [e for e, _ in grid_checkpoints([(e, Path(str(e))) for e in (2, 3, 4, 6, 7)], run)]
    [2, 4, 6, 7]
    """
    return _on_grid(checkpoints, _grid(Path(run)))


def _on_grid(checkpoints: Sequence[tuple[int, Path]], grid: tuple[int, Any] | None) -> list[tuple[int, Path]]:
    """The checkpoints whose epoch is on ``grid`` (``(checkpoint_every, final epoch)``); all when it is None."""
    if grid is None:
        return list(checkpoints)
    every, final = grid
    return [(e, p) for e, p in checkpoints if e % every == 0 or e == final]


def _grid(run: Path) -> tuple[int, Any] | None:
    """``(checkpoint_every, epochs)`` from the run's ``run.json``, or None when it names no grid (yet)."""
    if not (run / "run.json").is_file():
        return None
    config = read_run_json(run).get("config")
    every = config.get("checkpoint_every") if isinstance(config, dict) else None
    if not isinstance(every, int) or every < 1:
        return None
    return every, config.get("epochs")


def _rl_functions(load_policy: Callable[[Path], Any] | None,
                  list_checkpoints: Callable[[Path], list[tuple[int, Path]]] | None
                  ) -> tuple[Callable[[Path], Any], Callable[[Path], list[tuple[int, Path]]]]:
    """The given functions, or the rl layer's :func:`~motorsynergy.rl.load_policy` and
    :func:`~motorsynergy.rl.list_checkpoints` (imported only when needed: they bring JAX)."""
    if load_policy is None or list_checkpoints is None:
        from motorsynergy import rl

        load_policy = load_policy or rl.load_policy
        list_checkpoints = list_checkpoints or rl.list_checkpoints
    return load_policy, list_checkpoints


class _EnvPool:
    """N envs per (env id, kwargs), built once and reused across the checkpoints of a run."""

    def __init__(self) -> None:
        self._envs: dict[str, list[gymnasium.Env]] = {}

    def get(self, env_id: str, env_kwargs: dict[str, Any] | None, n: int) -> list[gymnasium.Env]:
        key = json.dumps([env_id, env_kwargs or {}], sort_keys=True, default=str)
        envs = self._envs.setdefault(key, [])
        while len(envs) < n:
            envs.append(make_env(env_id, env_kwargs))
        return envs[:n]

    def close(self) -> None:
        for envs in self._envs.values():
            for env in envs:
                env.close()
        self._envs.clear()


def collect_run(
    run: str | os.PathLike[str],
    config: CollectConfig | None = None,
    *,
    every: int = 1,
    epochs: Sequence[int] | None = None,
    progress: Progress | None = None,
    load_policy: Callable[[Path], Any] | None = None,
    list_checkpoints: Callable[[Path], list[tuple[int, Path]]] | None = None,
    all_checkpoints: bool = False,
) -> CollectReport:
    """Collect ``rollouts/<epoch>.npz`` for the selected checkpoints of ``run`` that lack a current one.

    Parameters
    ----------
    run : path
        Run folder (``<results>/<experiment>/<env-id>/<algo>/seed-<k>``).
    config : CollectConfig
        Episodes, steps and reset seeds (reference: 10 × 1000).
    every, epochs
        Checkpoint selection, see :func:`select_checkpoints`.
    progress : Progress, optional
        Where progress goes (default: printed lines).
    load_policy, list_checkpoints
        The rl layer's functions (default: :func:`motorsynergy.rl.load_policy` and
        :func:`motorsynergy.rl.list_checkpoints`); replaceable to evaluate other policies.
    all_checkpoints : bool
        Also collect checkpoints off the grid (see the module docstring); ignored when ``epochs`` is given.
    """
    run = Path(run)
    config = config or CollectConfig()
    progress = progress or Progress()
    load_policy, list_checkpoints = _rl_functions(load_policy, list_checkpoints)
    if not run.is_dir():
        raise MotorsynergyError("run folder not found", where=str(run), fix="check the path, or train it first")
    with folder_lock(run, what=f"run {run}"):
        return _collect_locked(run, config, every, epochs, progress, load_policy, list_checkpoints,
                               all_checkpoints)


def _collect_locked(run: Path, config: CollectConfig, every: int, epochs: Sequence[int] | None,
                    progress: Progress, load_policy: Callable[[Path], Any],
                    list_checkpoints: Callable[[Path], list[tuple[int, Path]]],
                    all_checkpoints: bool) -> CollectReport:
    available = list_checkpoints(run)
    if epochs is None and not all_checkpoints:
        available = grid_checkpoints(available, run)
    chosen = select_checkpoints(available, every=every, epochs=epochs)
    if not chosen:
        raise MotorsynergyError(
            f"no complete checkpoint to collect (every={every})",
            where=str(run / "checkpoints"),
            fix="train the run first, or lower --every",
        )
    manifest = Manifest(run)
    report = CollectReport()
    tracker = progress.stage(
        "collect", run_label(run), len(chosen), f"{config.n_episodes} x {config.n_steps} steps per checkpoint"
    )
    # every checkpoint's state first, and the current ones reported first: the time left then counts only
    # the checkpoints still to collect (skips interleaved with work made it count the skipped ones too)
    states = [(epoch, checkpoint, *_to_do(manifest, run, epoch, checkpoint, config))
              for epoch, checkpoint in chosen]
    for epoch, _, _, reason in states:
        if reason is None:
            report.skipped.append(epoch)
            tracker.skip(f"checkpoint {epoch}")
    pool = _EnvPool()
    try:
        for epoch, checkpoint, wanted, reason in states:
            if reason is None:
                continue
            if reason != "missing":
                report.redone[epoch] = reason
                name = rollout_path(run, epoch).name
                tracker.redo(f"checkpoint {epoch}: {name} is {reason}; collecting it again")
            seconds = _collect_checkpoint(run, epoch, checkpoint, config, wanted, reason, manifest, pool,
                                          load_policy)
            report.collected.append(epoch)
            tracker.done_item(f"checkpoint {epoch}", seconds)
    finally:
        pool.close()
    tracker.finish(f"{len(report.collected)} collected, {len(report.skipped)} already done")
    return report


def _to_do(manifest: Manifest, run: Path, epoch: int, checkpoint: Path,
           config: CollectConfig) -> tuple[str, str | None]:
    """The fingerprint the checkpoint's rollout file is made from (format, collection settings, checkpoint),
    and why it must be collected (``"missing"``, or what is wrong with the file), None when it is current."""
    wanted = fingerprint("rollouts", COLLECT_FORMAT, config.as_dict(), checkpoint_signature(checkpoint))
    return wanted, manifest.is_current("rollouts", f"{epoch:06d}", rollout_path(run, epoch), wanted)


def _collect_checkpoint(run: Path, epoch: int, checkpoint: Path, config: CollectConfig, wanted: str,
                        reason: str, manifest: Manifest, pool: _EnvPool,
                        load_policy: Callable[[Path], Any]) -> float:
    """Roll out one checkpoint, write ``rollouts/<epoch>.npz`` and record it; the seconds it took.

    ``reason`` is why it is (re)collected (``"missing"``, or what was wrong with the old file).
    """
    key = f"{epoch:06d}"
    if reason != "missing":
        manifest.forget("rollouts", key)
    started = time.perf_counter()
    policy = load_policy(checkpoint)
    envs = pool.get(policy.env_id, policy.env_kwargs, config.n_episodes)
    rollouts = collect_policy(policy, policy.env_id, policy.env_kwargs, config, epoch=epoch, envs=envs)
    rollouts.source = run_label(run)
    out = rollout_path(run, epoch)
    save_rollouts(out, rollouts)
    seconds = time.perf_counter() - started
    manifest.record("rollouts", key, out, wanted, epoch=epoch, seconds=round(seconds, 3))
    return seconds


def collect_ready(run: str | os.PathLike[str], config: CollectConfig, *, every: int = 1,
                  should_stop: Callable[[], bool] = lambda: False, pool: _EnvPool | None = None,
                  load_policy: Callable[[Path], Any] | None = None,
                  list_checkpoints: Callable[[Path], list[tuple[int, Path]]] | None = None) -> list[int]:
    """Collect the grid checkpoints of ``run`` that exist now and lack a current rollout file, **without
    taking the run's lock**; the epochs collected.

    Only for collecting while the run trains (:mod:`motorsynergy.experiments.follow_collect`): the
    pipeline that started the training holds the experiment's lock and its trainer the run's, so no
    other command writes this run, and the trainer writes only ``checkpoints/`` (each one renamed into
    place complete), ``run.json`` and ``progress.csv``. A run whose ``run.json`` does not name its
    checkpoint grid yet is left for the next call. ``should_stop`` is asked before each checkpoint.
    """
    run = Path(run)
    grid = _grid(run)
    if grid is None:
        return []
    load_policy, list_checkpoints = _rl_functions(load_policy, list_checkpoints)
    chosen = select_checkpoints(_on_grid(list_checkpoints(run), grid), every=every)
    manifest = Manifest(run)
    own_pool = pool is None
    pool = pool or _EnvPool()
    collected: list[int] = []
    try:
        for epoch, checkpoint in chosen:
            if should_stop():
                break
            wanted, reason = _to_do(manifest, run, epoch, checkpoint, config)
            if reason is not None:
                _collect_checkpoint(run, epoch, checkpoint, config, wanted, reason, manifest, pool, load_policy)
                collected.append(epoch)
    finally:
        if own_pool:
            pool.close()
    return collected
