"""The collect stage: rollouts of every (selected) checkpoint of a run, skipping those already collected.

For each checkpoint ``checkpoints/<epoch>/`` the output is ``rollouts/<epoch>.npz``.
It is skipped when the run's manifest records it with the current fingerprint
(collection config, checkpoint contents, code version) and its checksum still
matches; otherwise the reason is reported (missing, truncated or corrupt, stale)
and it is collected again. Envs are built once per run and reused for every
checkpoint (each episode is reset with its seed, so reuse changes nothing).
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
from motorsynergy.rollouts import CollectConfig, collect_policy, make_env
from motorsynergy.rollouts.collect import COLLECT_FORMAT
from motorsynergy.rundata import rollout_path, save_rollouts

__all__ = ["CollectReport", "collect_run", "run_label", "select_checkpoints"]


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
    """
    run = Path(run)
    config = config or CollectConfig()
    progress = progress or Progress()
    if load_policy is None or list_checkpoints is None:
        from motorsynergy import rl

        load_policy = load_policy or rl.load_policy
        list_checkpoints = list_checkpoints or rl.list_checkpoints
    if not run.is_dir():
        raise MotorsynergyError("run folder not found", where=str(run), fix="check the path, or train it first")
    chosen = select_checkpoints(list_checkpoints(run), every=every, epochs=epochs)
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
    pool = _EnvPool()
    try:
        for epoch, checkpoint in chosen:
            key = f"{epoch:06d}"
            out = rollout_path(run, epoch)
            wanted = fingerprint("rollouts", COLLECT_FORMAT, config.as_dict(), checkpoint_signature(checkpoint))
            reason = manifest.is_current("rollouts", key, out, wanted)
            if reason is None:
                report.skipped.append(epoch)
                tracker.skip(f"checkpoint {epoch}")
                continue
            if reason != "missing":
                report.redone[epoch] = reason
                tracker.redo(f"checkpoint {epoch}: {out.name} is {reason}; collecting it again")
                manifest.forget("rollouts", key)
            started = time.perf_counter()
            policy = load_policy(checkpoint)
            envs = pool.get(policy.env_id, policy.env_kwargs, config.n_episodes)
            rollouts = collect_policy(policy, policy.env_id, policy.env_kwargs, config, epoch=epoch, envs=envs)
            save_rollouts(out, rollouts)
            seconds = time.perf_counter() - started
            manifest.record("rollouts", key, out, wanted, epoch=epoch, seconds=round(seconds, 3))
            report.collected.append(epoch)
            tracker.done_item(f"checkpoint {epoch}", seconds)
    finally:
        pool.close()
    tracker.finish(f"{len(report.collected)} collected, {len(report.skipped)} already done")
    return report
