"""Import of the reference system's collected data (docs/reference.md, 'Reference file names', 'Performance terms')
into motorsynergy run folders.

Reference layout::

    trajectory_npy/actions_npy/<name>.npy          (N, L, D) float, or (N,) object array of ragged episodes
    trajectory_npy/states_npy/<name>.npy           same layout, last axis = observation size
    trajectory_npy/reward_energy_dict/<name>.npy   pickled OrderedDict: ori-return-*, total-energy-*
    trajectory_npy/pure_reward_dict/<name>.npy     pickled OrderedDict: pure-return-average/-std (may be missing)

``<name> = <abrv><ene_sub>_C<checkpoint>_<trial>``, e.g. ``HC_E0_C3000_r1``, ``HC_E0_TD3_C100_v3r1``,
``FCheavy_sLGv4_C400_s3r2``. Each (``<abrv><ene_sub>``, trial) becomes one run folder
``<results>/<experiment>/<env-id>/<algo>/seed-<trial>`` with ``run.json`` (status ``"imported"``,
``analysis_agent`` = the abbreviation) and one ``rollouts/<checkpoint>.npz`` per checkpoint whose
``stats/*`` come from the reward dictionaries. Pickles are read with a restricted unpickler
(:mod:`motorsynergy.synergy.safe_npy`). Every file is read and checked before anything is written,
and each run folder appears atomically.
"""

from __future__ import annotations

import collections
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy import __version__
from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import atomic_directory, atomic_write_json, read_json
from motorsynergy.rundata import Rollouts, rollout_path, run_dir, save_rollouts
from motorsynergy.synergy.safe_npy import read_npy

__all__ = ["LegacyName", "find_trajectory_folder", "import_legacy", "parse_legacy_name", "read_legacy_checkpoint"]

#: Reference energy-tag abbreviations (docs/reference.md, 'Reference file names') -> task names of the env ids.
ENERGY_TAGS = {
    "E0": "Energy0",
    "E1": "EnergyOne",
    "Ep5": "EnergyPoint5",
    "Ep1": "EnergyPoint1",
    "Ez": "Energyz",
    "Ep25": "EnergyPoint25",
    "Ealt": "EnergyAlt",
    "sR": "smallRange",
    "bR": "bigRange",
    "lS": "LessSpring",
    "mS": "MoreSpring",
    "maxS": "ExSpring",
    "maxST": "ExSpringT",
    "maxSG": "ExSpringG",
    "minS": "MinSpring",
    "minST": "MinSpringT",
    "minSG": "MinSpringG",
    "sL": "Symloss",
    "sLG": "SymlossG",
    "sLT": "SymlossT",
    "sLGfblr": "SymlossGfblr",
}
_SUBFOLDERS = ("actions_npy", "states_npy", "reward_energy_dict", "pure_reward_dict")
_NAME = re.compile(r"^(?P<abrv>[A-Za-z0-9]+)_(?P<ene>[A-Za-z0-9_]+?)_C(?P<c>\d+)_(?P<trial>[A-Za-z0-9]+)$")
_ENE = re.compile(r"^(?P<tag>[A-Za-z0-9]+?)(?P<td3>_TD3)?(?:v(?P<ver>\d+))?$")


def _domain(abrv: str) -> str:
    """Inverse of the reference abbreviation (docs/reference.md, 'Reference file names'): ``HC`` ->
    ``HalfCheetah``, ``HCsquat4dof`` -> ``HalfCheetahSquat4dof``."""
    if abrv == "HCheavy":
        return "HalfCheetahHeavy"
    if abrv == "FCheavy":
        return "FullCheetahHeavy"
    if abrv == "FC":
        return "FullCheetah"
    if abrv.startswith("HCsquat"):
        return "HalfCheetahSquat" + abrv[len("HCsquat") :]
    if abrv == "HC" or re.match(r"^HC\d", abrv):
        return "HalfCheetah" + abrv[2:]
    return abrv


@dataclass(frozen=True)
class LegacyName:
    """A parsed reference file name ``<abrv><ene_sub>_C<checkpoint>_<trial>``."""

    abrv: str
    ene_sub: str
    checkpoint: int
    trial: str
    env_id: str
    algo: str

    @property
    def base(self) -> str:
        """``<abrv><ene_sub>``, e.g. ``HC_E0_TD3``."""
        return f"{self.abrv}_{self.ene_sub}"

    @property
    def trial_name(self) -> str:
        """The reference trial name of the CSVs (docs/reference.md, 'Trial and summary statistics'), e.g.
        ``HC_E0_r1``."""
        return f"{self.base}_{self.trial}"


def parse_legacy_name(name: str, *, where: str | None = None) -> LegacyName:
    """Parse a reference file name (without ``.npy``).

    Examples
    --------
    >>> n = parse_legacy_name("FCheavy_sLGv4_C400_s3r2")
    >>> (n.env_id, n.algo, n.checkpoint, n.trial, n.abrv)
    ('FullCheetahHeavy-SymlossG-v4', 'sac', 400, 's3r2', 'FCheavy')
    >>> parse_legacy_name("HC_E0_TD3_C100_v3r1").env_id, parse_legacy_name("HC_E0_TD3_C100_v3r1").algo
    ('HalfCheetah-Energy0-v0', 'td3')
    """
    where = where or name
    match = _NAME.match(name)
    ene = _ENE.match(match.group("ene")) if match else None
    if match is None or ene is None:
        raise MotorsynergyError(
            f"file name {name!r} does not follow <abrv>_<energy tag>_C<checkpoint>_<trial>",
            where=where,
            fix="rename it like HC_E0_C3000_r1, or move it out of the folder",
        )
    tag = ene.group("tag")
    if tag in ENERGY_TAGS:
        task = ENERGY_TAGS[tag]
    elif tag.startswith("sD"):
        task = "Symdup" + tag[2:]
    else:
        raise MotorsynergyError(
            f"unknown energy tag {tag!r} in {name!r}",
            where=where,
            fix=f"use one of {sorted(ENERGY_TAGS)} or sD<variant>",
        )
    version = ene.group("ver") or "0"
    return LegacyName(
        abrv=match.group("abrv"),
        ene_sub=match.group("ene"),
        checkpoint=int(match.group("c")),
        trial=match.group("trial"),
        env_id=f"{_domain(match.group('abrv'))}-{task}-v{version}",
        algo="td3" if ene.group("td3") else "sac",
    )


def find_trajectory_folder(folder: str | os.PathLike[str]) -> Path:
    """The ``trajectory_npy`` folder: ``folder`` itself, or the one found below it."""
    root = Path(folder)
    if not root.is_dir():
        raise MotorsynergyError(
            "folder not found", where=str(root), fix="pass the reference trajectory_npy folder"
        )
    if (root / "actions_npy").is_dir():
        return root
    found = sorted(p.parent for p in root.rglob("actions_npy") if p.is_dir())
    if not found:
        raise MotorsynergyError(
            "no trajectory_npy/actions_npy folder inside",
            where=str(root),
            fix="pass experiments_results/collected_actions/trajectory_npy of the reference system",
        )
    return found[0]


def _episodes(value: Any, path: Path, what: str) -> tuple[np.ndarray, np.ndarray]:
    """A (N, L, K) float array or a ragged (N,) object array -> (padded (N, Lmax, K) with NaN, lengths)."""
    if isinstance(value, np.ndarray) and value.dtype == object and value.shape == ():
        value = value.item()  # np.save of a non-array object (e.g. a dict) gives a 0-d object array
    if not isinstance(value, np.ndarray):
        raise MotorsynergyError(
            f"expected {what} (an array of episodes), found a {type(value).__name__}",
            where=str(path),
            fix=f"this file is not a {what} file; check that it is in the right folder",
        )
    if value.dtype != object:
        if value.ndim != 3 or 0 in value.shape:
            raise MotorsynergyError(
                f"{what} must be (n_episodes, n_steps, size), found shape {value.shape}",
                where=str(path),
                fix=f"this file is not a {what} file of the reference layout",
            )
        arr = value.astype(np.float64)
        lengths = np.full(arr.shape[0], arr.shape[1], dtype=np.int64)
    else:
        if value.ndim != 1 or value.shape[0] == 0:
            raise MotorsynergyError(
                f"ragged {what} must be a (n_episodes,) object array, found shape {value.shape}",
                where=str(path),
            )
        try:
            episodes = [np.asarray(e, dtype=np.float64) for e in value]
        except (TypeError, ValueError) as exc:
            raise MotorsynergyError(
                f"ragged {what} episodes are not numeric arrays ({exc})",
                where=str(path),
            ) from exc
        if any(e.ndim != 2 or e.shape[0] == 0 for e in episodes) or len({e.shape[1] for e in episodes}) != 1:
            raise MotorsynergyError(
                f"ragged {what} episodes must be (n_steps, size) with one size, found "
                f"{[e.shape for e in episodes]}",
                where=str(path),
            )
        lengths = np.array([e.shape[0] for e in episodes], dtype=np.int64)
        arr = np.full((len(episodes), int(lengths.max()), episodes[0].shape[1]), np.nan)
        for i, e in enumerate(episodes):
            arr[i, : e.shape[0]] = e
    valid = np.arange(arr.shape[1])[None, :] < lengths[:, None]
    if not np.isfinite(arr[valid]).all():
        raise MotorsynergyError(
            f"{what} hold NaN/inf values", where=str(path), fix="the reference data is damaged; collect it again"
        )
    return arr, lengths


_REWARD_KEYS = {
    "ori_return_mean": "ori-return-average",
    "ori_return_std": "ori-return-std",
    "energy_mean": "total-energy-average",
    "energy_std": "total-energy-std",
}
_PURE_KEYS = {"pure_return_mean": "pure-return-average", "pure_return_std": "pure-return-std"}


def _dict_stats(value: Any, path: Path, keys: dict[str, str]) -> dict[str, float]:
    if isinstance(value, np.ndarray) and value.dtype == object and value.shape == ():
        value = value.item()  # np.save(dict) stores a 0-d object array
    if not isinstance(value, dict):
        raise MotorsynergyError(
            f"expected a dictionary, found {type(value).__name__}",
            where=str(path),
            fix="this file is not a reward dictionary of the reference layout",
        )
    stats = {}
    for ours, theirs in keys.items():
        if theirs not in value:
            raise MotorsynergyError(
                f"missing key {theirs!r}; found {sorted(map(str, value))}",
                where=str(path),
                fix="the dictionary is not a reference reward dictionary",
            )
        try:
            stats[ours] = float(value[theirs])
        except (TypeError, ValueError) as exc:
            raise MotorsynergyError(f"{theirs!r} is not a number: {value[theirs]!r}", where=str(path)) from exc
    return stats


def read_legacy_checkpoint(root: Path, name: str) -> Rollouts:
    """Read and check the four files of one checkpoint; return them as :class:`Rollouts`."""
    parsed = parse_legacy_name(name, where=str(root / "actions_npy" / f"{name}.npy"))
    paths = {sub: root / sub / f"{name}.npy" for sub in _SUBFOLDERS}
    actions, lengths = _episodes(
        read_npy(paths["actions_npy"], allow_objects=True), paths["actions_npy"], "actions"
    )
    if not paths["states_npy"].is_file():
        raise MotorsynergyError(
            "states file missing (the window rule needs the observations)",
            where=str(paths["states_npy"]),
            fix="copy states_npy/ from the reference data as well",
        )
    states, state_lengths = _episodes(
        read_npy(paths["states_npy"], allow_objects=True), paths["states_npy"], "states"
    )
    if not np.array_equal(lengths, state_lengths):
        raise MotorsynergyError(
            f"episode lengths of actions {lengths.tolist()} and states {state_lengths.tolist()} differ",
            where=str(paths["states_npy"]),
            fix="the two files do not belong together",
        )
    if not paths["reward_energy_dict"].is_file():
        raise MotorsynergyError(
            "reward dictionary missing (the reference wrote none when every episode lacked an info key)",
            where=str(paths["reward_energy_dict"]),
            fix="collect this checkpoint again, or remove its actions file",
        )
    reward = read_npy(paths["reward_energy_dict"], allow_objects=True)
    stats = _dict_stats(reward, paths["reward_energy_dict"], _REWARD_KEYS)
    stats.update({k: math.nan for k in _PURE_KEYS})
    if paths["pure_reward_dict"].is_file():
        pure = read_npy(paths["pure_reward_dict"], allow_objects=True)
        stats.update(_dict_stats(pure, paths["pure_reward_dict"], _PURE_KEYS))
    return Rollouts(actions=actions, observations=states, lengths=lengths, epoch=parsed.checkpoint, stats=stats)


def _scan(root: Path) -> dict[tuple[str, str], list[LegacyName]]:
    runs: dict[tuple[str, str], list[LegacyName]] = collections.defaultdict(list)
    files = sorted((root / "actions_npy").glob("*.npy"))
    if not files:
        raise MotorsynergyError("no .npy files", where=str(root / "actions_npy"), fix="check the folder")
    for path in files:
        parsed = parse_legacy_name(path.stem, where=str(path))
        runs[(parsed.base, parsed.trial)].append(parsed)
    return {key: sorted(names, key=lambda n: n.checkpoint) for key, names in sorted(runs.items())}


def _earlier_import(run: Path) -> list[int]:
    """The checkpoints an earlier ``import-legacy`` wrote into ``run``; refuse a folder it did not write."""
    record = run / "run.json"
    try:
        meta = read_json(record) if record.is_file() else {}
    except MotorsynergyError:
        meta = {}
    checkpoints = meta.get("checkpoints") if isinstance(meta, dict) else None
    if not isinstance(meta, dict) or meta.get("status") != "imported" or not isinstance(checkpoints, list) \
            or not all(isinstance(c, int) and not isinstance(c, bool) for c in checkpoints):
        raise MotorsynergyError(
            "this folder was not written by import-legacy (its run.json does not say status 'imported'), "
            "so --force will not replace it",
            where=str(run), fix="import into another --experiment, or move the folder away yourself")
    return [int(c) for c in checkpoints]


def import_legacy(
    folder: str | os.PathLike[str],
    results: str | os.PathLike[str],
    experiment: str = "legacy",
    *,
    force: bool = False,
) -> list[Path]:
    """Convert the reference ``trajectory_npy`` data into motorsynergy run folders.

    Returns the run folders written. Every file is read and checked first; nothing is written if any
    file is bad. A run folder that already exists is refused unless ``force`` (``--force``), and even
    then only a folder that an earlier import wrote (``run.json`` status ``imported``) is updated: its
    rollout files and ``run.json`` are rewritten (each atomically), the rollouts of the earlier import's
    checkpoints that this import lacks are removed, and every other file in it (a user's notes, the
    analysis tables) is left alone.
    """
    root = find_trajectory_folder(folder)
    runs = _scan(root)
    existing = [run_dir(results, experiment, n[0].env_id, n[0].algo, n[0].trial) for n in runs.values()]
    existing = [p for p in existing if p.exists()]
    if existing and not force:
        raise MotorsynergyError(
            f"{len(existing)} run folder(s) already exist, e.g. {existing[0]}",
            where=str(Path(results) / experiment),
            fix="pass --force to replace them, or import into another --experiment",
        )
    earlier = {p: _earlier_import(p) for p in existing}
    for names in runs.values():  # pass 1: read and check everything, write nothing
        dims = set()
        for n in names:
            ro = read_legacy_checkpoint(root, f"{n.base}_C{n.checkpoint}_{n.trial}")
            dims.add((ro.actions.shape[2], ro.observations.shape[2]))
        if len(dims) != 1:
            raise MotorsynergyError(
                f"checkpoints of {names[0].trial_name} disagree on (action, observation) sizes {sorted(dims)}",
                where=str(root),
                fix="the files of one run must come from one agent",
            )
    written = []
    for names in runs.values():  # pass 2: write each run folder (a new one atomically as a whole)
        first = names[0]
        target = run_dir(results, experiment, first.env_id, first.algo, first.trial)
        record = {
            "env_id": first.env_id,
            "env_kwargs": {},
            "algo": first.algo,
            "seed": first.trial,
            "analysis_agent": first.abrv,
            "status": "imported",
            "legacy_name": first.trial_name,
            "legacy_source": str(root),
            "checkpoints": [n.checkpoint for n in names],
            "motorsynergy_version": __version__,
        }
        if target in earlier:
            for n in names:
                save_rollouts(rollout_path(target, n.checkpoint),
                              read_legacy_checkpoint(root, f"{n.base}_C{n.checkpoint}_{n.trial}"))
            for epoch in sorted(set(earlier[target]) - set(record["checkpoints"])):
                rollout_path(target, epoch).unlink(missing_ok=True)
            atomic_write_json(target / "run.json", record)
        else:
            with atomic_directory(target) as tmp:
                for n in names:
                    save_rollouts(rollout_path(tmp, n.checkpoint),
                                  read_legacy_checkpoint(root, f"{n.base}_C{n.checkpoint}_{n.trial}"))
                atomic_write_json(tmp / "run.json", record)
        written.append(target)
    return written
