"""The on-disk format of runs and rollouts: the contract between the layers.

Why a module of its own: training (``rl``) writes runs, collection (``rollouts``)
and the legacy importer (``synergy.legacy``) write rollout files, and the
analysis (``synergy``) reads them. None of those layers may import the others,
so the schema lives here, below all of them, with numpy as its only dependency.

Run folder (one agent, one seed)::

    <results>/<experiment>/<env-id>/<algo>/seed-<k>/
        run.json                 RUN_JSON keys below
        progress.csv             one row per epoch (rl)
        checkpoints/<epoch:06d>/ one folder per checkpoint (rl; complete once renamed into place)
        rollouts/<epoch:06d>.npz one file per collected checkpoint (schema below)
        synergy.csv              one row per checkpoint (synergy)

Rollout file (``.npz``, never pickled), N episodes padded to the longest length L::

    actions          float (N, L, D)  raw policy actions in [-1, 1]; NaN past each episode's end
    applied_actions  float (N, L, J)  actions the body received (after clipping and gait coupling); J = D
                                      except in synergy space, where D synergies drive J joints
    observations     float (N, L, O)  observation *after* each step (the reset observation is not stored)
    lengths          int   (N,)       steps in each episode
    reset_seeds      int   (N,)       seed passed to ``env.reset`` per episode; -1 where unknown (legacy)
    epoch            int   ()         checkpoint epoch
    source           str   ()         ``<env-id>/<algo>/seed-<k>`` of the run that made it (optional; checked
                                      against the folder the file lies in)
    info/<key>       float (N, L)     every scalar per-step ``info`` term (``ori_reward``, ``energy``, ...)
    stats/<name>     float ()         episode statistics, see STAT_NAMES

``stats`` exist so that imported reference data, which kept only the means of its
per-episode sums, flows through the same analysis as freshly collected data.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import load_npz, read_json, save_npz
from motorsynergy.infokeys import ENERGY, ORI_REWARD

__all__ = [
    "RUN_JSON",
    "STAT_NAMES",
    "Rollouts",
    "check_experiment_name",
    "checkpoint_dir",
    "episode_stats",
    "load_rollouts",
    "read_run_json",
    "rollout_files",
    "rollout_path",
    "run_dir",
    "save_rollouts",
]

#: Keys every ``run.json`` holds (more may follow): what made the run and how to analyse it.
RUN_JSON = (
    "env_id",  # registered id, e.g. "HalfCheetah-Energy0-v0"
    "env_kwargs",  # overrides passed to motorsynergy.make
    "algo",  # "sac", "td3", ...
    "seed",  # int seed, or the reference trial name ("r1") for imported runs
    "analysis_agent",  # key of the synergy analysis-settings table, e.g. "HC", "FCheavy", "VA6dof"
    "status",  # "running", "complete", "failed", "imported"
)

#: Per-file episode statistics (means and population std over the N episodes of per-episode sums).
STAT_NAMES = (
    "ori_return_mean",  # P: mean over episodes of sum_t info["ori_reward"] (+ L*v* for speed tasks)
    "ori_return_std",
    "energy_mean",  # E: mean over episodes of sum_t info["energy"]
    "energy_std",
    "pure_return_mean",  # PP: mean over episodes of sum_t (pure task term); NaN when the task has none
    "pure_return_std",
)


#: ``status`` values of ``run.json``.
RUN_STATUSES = ("running", "complete", "failed", "interrupted", "imported")
_NAME_PART = re.compile(r"^[^/\\\x00]+$")  # one path part: no separators, no NUL


def _single_part(name: object) -> bool:
    return isinstance(name, str) and bool(_NAME_PART.match(name)) and name not in (".", "..") \
        and not name.startswith(".")


def check_experiment_name(name: str, where: str = "--experiment") -> str:
    """``name`` if it is one folder name (no ``/``, no ``..``); results never land outside ``--results``."""
    if not _single_part(name):
        raise MotorsynergyError(
            f"experiment name {name!r} is not a single folder name (results would land outside --results)",
            where=where,
            fix="use a plain name without '/', '\\' or a leading '.', e.g. --experiment hc_energy",
        )
    return name


def run_dir(results: str | os.PathLike[str], experiment: str, env_id: str, algo: str, seed: int | str) -> Path:
    """``<results>/<experiment>/<env-id>/<algo>/seed-<k>``: fixed, so a re-run finds and resumes it.

    Every part must be a single folder name, so a run can never be written outside ``results``.
    """
    check_experiment_name(experiment)
    for label, part in (("env id", env_id), ("algorithm", algo), ("seed", str(seed))):
        if not _single_part(str(part)):
            raise MotorsynergyError(f"{label} {part!r} cannot be a folder name", where=label,
                                    fix="use a plain name without '/', '\\' or a leading '.'")
    return Path(results) / experiment / env_id / algo / f"seed-{seed}"


def read_run_json(run: str | os.PathLike[str]) -> dict:
    """``<run>/run.json``, checked for shape: every command refuses a malformed one before using it.

    Checks: a JSON object; ``env_id`` and ``algo`` non-empty strings; ``seed`` an integer >= 0
    (a trial name such as ``"r1"`` only for ``status == "imported"``) that matches the folder name
    ``seed-<seed>`` when the folder has that form; ``env_kwargs`` an object; ``status`` one of
    :data:`RUN_STATUSES`; ``analysis_agent`` a string or null.
    """
    path = Path(run) / "run.json"
    meta = read_json(path)
    fix = "restore run.json from a backup, or delete the run folder and train it again"

    def bad(what: str) -> MotorsynergyError:
        return MotorsynergyError(f"malformed run.json: {what}", where=str(path), fix=fix)

    if not isinstance(meta, dict):
        raise bad(f"expected a JSON object, found a {type(meta).__name__}")
    for key in ("env_id", "algo"):
        if not isinstance(meta.get(key), str) or not meta[key]:
            raise bad(f"{key} must be a non-empty string, found {meta.get(key)!r}")
    status = meta.get("status")
    if status not in RUN_STATUSES:
        raise bad(f"status must be one of {list(RUN_STATUSES)}, found {status!r}")
    seed = meta.get("seed")
    if status == "imported":
        if not isinstance(seed, (int, str)) or isinstance(seed, bool) or not _single_part(str(seed)):
            raise bad(f"seed must be an integer or a trial name, found {seed!r}")
    elif not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise bad(f"seed must be an integer >= 0, found {seed!r}")
    folder = Path(run).resolve().name
    if folder.startswith("seed-") and folder != f"seed-{seed}":
        raise bad(f"seed {seed!r} does not match the folder name {folder!r}")
    if not isinstance(meta.get("env_kwargs", {}), dict):
        raise bad(f"env_kwargs must be an object, found {meta.get('env_kwargs')!r}")
    agent = meta.get("analysis_agent")
    if agent is not None and not isinstance(agent, str):
        raise bad(f"analysis_agent must be a string or null, found {agent!r}")
    return meta


def checkpoint_dir(run: str | os.PathLike[str], epoch: int) -> Path:
    """Fixed-width checkpoint folder, so that names sort in training order."""
    return Path(run) / "checkpoints" / f"{int(epoch):06d}"


def rollout_path(run: str | os.PathLike[str], epoch: int) -> Path:
    """Fixed-width rollout file of one checkpoint."""
    return Path(run) / "rollouts" / f"{int(epoch):06d}.npz"


def rollout_files(run: str | os.PathLike[str]) -> list[tuple[int, Path]]:
    """``(epoch, path)`` of every ``rollouts/<epoch>.npz`` of a run, in epoch order (other names ignored)."""
    files = [(int(p.stem), p) for p in (Path(run) / "rollouts").glob("*.npz") if re.fullmatch(r"[0-9]+", p.stem)]
    return sorted(files)


def require_rollout_files(run: str | os.PathLike[str]) -> list[tuple[int, Path]]:
    """:func:`rollout_files`, refused when there are none (nothing to analyse yet)."""
    files = rollout_files(run)
    if not files:
        raise MotorsynergyError("no rollout files (rollouts/<epoch>.npz)", where=str(run),
                                fix="collect the run's checkpoints first (`motorsynergy collect RUN`), or import "
                                "the reference's data (`motorsynergy import-legacy`)")
    return files


@dataclass
class Rollouts:
    """The rollouts of one checkpoint (shapes in the module docstring)."""

    actions: np.ndarray  # (n_episodes, n_steps, n_joints)
    observations: np.ndarray  # (n_episodes, n_steps, obs_dim)
    lengths: np.ndarray  # (n_episodes,)
    epoch: int
    applied_actions: np.ndarray | None = None  # defaults to ``actions``
    reset_seeds: np.ndarray | None = None  # defaults to -1 (unknown)
    info: dict[str, np.ndarray] = field(default_factory=dict)  # key -> (n_episodes, n_steps)
    stats: dict[str, float] = field(default_factory=dict)  # STAT_NAMES -> value
    source: str | None = None  # "<env-id>/<algo>/seed-<k>" of the run that made it; None: unknown

    def __post_init__(self) -> None:
        self.actions = np.asarray(self.actions)
        self.observations = np.asarray(self.observations)
        self.lengths = np.asarray(self.lengths, dtype=np.int64)
        if self.applied_actions is None:
            self.applied_actions = self.actions
        self.applied_actions = np.asarray(self.applied_actions)
        if self.reset_seeds is None:
            self.reset_seeds = np.full(self.lengths.shape, -1, dtype=np.int64)
        self.reset_seeds = np.asarray(self.reset_seeds, dtype=np.int64)
        self.validate()

    @property
    def n_episodes(self) -> int:
        return int(self.lengths.shape[0])

    def validate(self, where: str = "rollouts") -> None:
        """Check shapes and lengths agree; raise :class:`MotorsynergyError` naming what is off."""
        if self.actions.ndim != 3:
            raise MotorsynergyError(
                f"actions must be (n_episodes, n_steps, n_joints), got shape {self.actions.shape}",
                where=where,
                fix="add an episode axis with actions[None] for a single episode",
            )
        n, length, _ = self.actions.shape
        if self.lengths.shape != (n,):
            raise MotorsynergyError(f"lengths must be ({n},), got {self.lengths.shape}", where=where)
        if n and (self.lengths.min() < 1 or self.lengths.max() > length):
            raise MotorsynergyError(
                f"episode lengths must lie in [1, {length}], got {self.lengths.min()}..{self.lengths.max()}",
                where=where,
            )
        if self.applied_actions.ndim != 3 or self.applied_actions.shape[:2] != self.actions.shape[:2]:
            raise MotorsynergyError(
                f"applied_actions must be ({n}, {length}, n_joints), got {self.applied_actions.shape}",
                where=where,
            )
        if self.observations.ndim != 3 or self.observations.shape[:2] != (n, length):
            raise MotorsynergyError(
                f"observations must be ({n}, {length}, obs_dim), got {self.observations.shape}", where=where
            )
        if self.reset_seeds.shape != (n,):
            raise MotorsynergyError(f"reset_seeds must be ({n},), got {self.reset_seeds.shape}", where=where)
        for key, value in self.info.items():
            if np.shape(value) != (n, length):
                raise MotorsynergyError(
                    f"info term {key!r} must be ({n}, {length}), got {np.shape(value)}", where=where
                )


def episode_sums(values: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Per-episode sums of a ``(N, L)`` info term, each episode over its own length (NaN padding ignored)."""
    values = np.asarray(values, dtype=np.float64)
    steps = np.arange(values.shape[1])[None, :] < np.asarray(lengths)[:, None]
    return np.where(steps, np.nan_to_num(values), 0.0).sum(axis=1)


def episode_stats(
    info: Mapping[str, np.ndarray],
    lengths: np.ndarray,
    *,
    pure_key: str | None,
    speed_offset: float = 0.0,
) -> dict[str, float]:
    """Statistics of per-episode sums (docs/reference.md, 'Performance terms'), each episode over its own length.

    ``speed_offset`` is the target speed v* of speed tasks: the reference added ``L_e * v*``
    to both the return and the pure return, turning ``-|v - v*|`` into ``v* - |v - v*|``.
    Standard deviations are population (ddof 0), as numpy's default in the reference.
    """
    lengths = np.asarray(lengths)

    def sums(key: str) -> np.ndarray:
        return episode_sums(info[key], lengths)

    ori = sums(ORI_REWARD) + lengths * speed_offset
    energy = sums(ENERGY)
    stats = {
        "ori_return_mean": float(ori.mean()),
        "ori_return_std": float(ori.std()),
        "energy_mean": float(energy.mean()),
        "energy_std": float(energy.std()),
        "pure_return_mean": float("nan"),
        "pure_return_std": float("nan"),
    }
    if pure_key is not None:
        pure = sums(pure_key) + lengths * speed_offset
        stats["pure_return_mean"] = float(pure.mean())
        stats["pure_return_std"] = float(pure.std())
    return stats


def save_rollouts(path: str | os.PathLike[str], rollouts: Rollouts, *, compress: bool = False) -> Path:
    """Write one checkpoint's rollouts atomically (see the module docstring for the schema).

    ``compress=True`` deflates the arrays (what earlier versions always did; both kinds load the same).
    """
    rollouts.validate(where=str(path))
    arrays: dict[str, np.ndarray] = {
        "actions": rollouts.actions,
        "applied_actions": rollouts.applied_actions,
        "observations": rollouts.observations,
        "lengths": rollouts.lengths,
        "reset_seeds": rollouts.reset_seeds,
        "epoch": np.asarray(rollouts.epoch, dtype=np.int64),
    }
    if rollouts.source is not None:
        arrays["source"] = np.asarray(str(rollouts.source))
    arrays.update({f"info/{k}": np.asarray(v) for k, v in rollouts.info.items()})
    arrays.update({f"stats/{k}": np.asarray(v, dtype=np.float64) for k, v in rollouts.stats.items()})
    # stored by default, not deflated: float64 trajectories shrink by only ~15 % (HalfCheetah, 10 x 1000
    # steps: 3.05 -> 2.59 MB) at ~18x the write time (184 vs 10 ms), ~1 % of a quick plan's job
    # (docs/benchmarks.md, section 13)
    return save_npz(path, arrays, compress=compress)


def load_rollouts(path: str | os.PathLike[str]) -> Rollouts:
    """Read a rollout file; a missing, truncated or malformed file raises :class:`MotorsynergyError`."""
    arrays = load_npz(path, required=("actions", "observations", "lengths", "epoch"))
    try:
        return Rollouts(
            actions=arrays["actions"],
            applied_actions=arrays.get("applied_actions"),
            observations=arrays["observations"],
            lengths=arrays["lengths"],
            reset_seeds=arrays.get("reset_seeds"),
            epoch=int(arrays["epoch"]),
            info={k[5:]: v for k, v in arrays.items() if k.startswith("info/")},
            stats={k[6:]: float(v) for k, v in arrays.items() if k.startswith("stats/")},
            source=str(arrays["source"]) if "source" in arrays else None,
        )
    except MotorsynergyError as exc:
        raise MotorsynergyError(exc.what, where=str(path), fix="delete it and collect it again") from exc
