"""Synergy similarity across checkpoints, seeds and bodies: "does the same synergy emerge, and when?"

Every checkpoint of every run gets its k spatial synergies (PCA, or NMF of the sign-split actions) from
the applied actions of its first ``n_episodes`` rollout episodes (end-aligned to the shortest, then an
optional fixed window). Two comparisons go into one table (:data:`SIMILARITY_COLUMNS`):

* ``to-final``: each checkpoint of a run against that run's final checkpoint; the run has *settled* at
  the first epoch from which every later checkpoint's similarity is >= a threshold (default 0.9);
* ``across-runs``: the final synergies of every pair of inputs with the same joint count (seeds of one
  env, or different bodies of equal joint count), and ``.npz`` synergy files (``synergy --save-synergies``).

Similarity is :func:`~motorsynergy.synergy.similarity.synergy_similarity` (matched |cosine|) with its
shuffled baseline.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rundata import load_rollouts, require_rollout_files
from motorsynergy.synergy.criteria import smallest_k
from motorsynergy.synergy.decompose import Method, spatial_synergy
from motorsynergy.synergy.preprocess import check_episodes, end_align
from motorsynergy.synergy.similarity import synergy_similarity
from motorsynergy.synergy.tables import write_csv

__all__ = [
    "SIMILARITY_COLUMNS",
    "SynergySet",
    "compare_synergy_sets",
    "file_synergy_set",
    "run_synergy_sets",
    "settled_epoch",
]

SIMILARITY_COLUMNS = (
    "comparison",
    "a",
    "epoch_a",
    "b",
    "epoch_b",
    "n_joints",
    "k",
    "similarity",
    "baseline_mean",
    "baseline_p95",
    "matched",
)


@dataclass(frozen=True, eq=False)
class SynergySet:
    """The synergies of one checkpoint (or one file): ``synergies`` (k, n_joints) and the VAF curve."""

    label: str
    epoch: int | None
    synergies: np.ndarray
    vaf: np.ndarray
    method: str = "pca"
    saved_k: int | None = None
    """For a synergy file: the number of synergies it holds (its own k); None for a run's checkpoint."""

    @property
    def n_joints(self) -> int:
        return int(self.synergies.shape[1])


def _run_label(run: Path) -> str:
    parts = run.parts
    return "/".join(parts[-3:]) if len(parts) >= 3 else str(run)


def _signed(w: np.ndarray, split: bool) -> np.ndarray:
    """Sign-split NMF synergies as signed joint vectors (positive part minus negative part)."""
    if not split:
        return w
    d = w.shape[1] // 2
    return w[:, :d] - w[:, d:]


def run_synergy_sets(
    run_dir: str | os.PathLike[str],
    k: int | None,
    *,
    method: Method = "pca",
    nmf_options: Mapping[str, Any] | None = None,
    window: tuple[int, int | None] = (0, None),
    n_episodes: int = 10,
) -> list[SynergySet]:
    """The k spatial synergies of every ``rollouts/<epoch>.npz`` of a run, in training order.

    ``k=None`` keeps all PCA components (choose k afterwards); NMF needs k (its solutions are not nested:
    the k-synergy fit is not the first k of a larger one). NMF runs on the sign-split actions when
    ``nmf_options["split"]`` is true, and its synergies are compared as signed joint vectors
    (positive minus negative part), so that PCA and NMF sets of one body remain comparable.
    """
    run = Path(run_dir)
    files = require_rollout_files(run)
    if method == "nmf" and k is None:
        raise MotorsynergyError("NMF similarity needs the number of synergies", where="--k", fix="pass --k K")
    options = dict(nmf_options or {})
    split = bool(options.get("split", False))
    start, length = window
    out = []
    for epoch, path in files:
        ro = load_rollouts(path)
        n = min(n_episodes, ro.n_episodes)
        actions, lengths = np.asarray(ro.applied_actions)[:n], ro.lengths[:n]
        actions = end_align(actions, lengths)
        stop = actions.shape[1] if length is None else start + length
        if start < 0 or stop > actions.shape[1] or stop <= start:
            raise MotorsynergyError(
                f"window [{start}, {stop}) does not fit episodes of {actions.shape[1]} steps",
                where=str(path),
                fix="choose a smaller --window",
            )
        x = check_episodes(actions[:, start:stop], where=str(path))
        d = x.shape[2]
        kk = d if k is None else k
        if method == "nmf":
            dec = spatial_synergy(x, kk, method="nmf", where=str(path), **options)
            w = _signed(dec.synergies, split)  # the kk-synergy fit
        else:
            dec = spatial_synergy(x, where=str(path))
            w = dec.synergies[:kk]
        out.append(SynergySet(label=_run_label(run), epoch=epoch, synergies=w, vaf=dec.vaf))
    return out


def file_synergy_set(path: str | os.PathLike[str]) -> SynergySet:
    """A ``synergy --save-synergies`` file (spatial synergies) as a set; its own k."""
    from motorsynergy.synergy.tool import load_synergies

    saved = load_synergies(path)
    if saved["kind"] != "spatial":
        raise MotorsynergyError(
            f"similarity compares spatial synergies; this file holds {saved['kind']} ones",
            where=str(path),
            fix="save spatial synergies (synergy --type spatial --save-synergies FILE.npz)",
        )
    synergies = _signed(saved["W"], saved["split"])
    return SynergySet(label=str(path), epoch=None, synergies=synergies, vaf=saved["vaf"], method=saved["method"],
                      saved_k=int(synergies.shape[0]))


def settled_epoch(epochs: Sequence[int], similarities: Sequence[float], threshold: float) -> int | None:
    """The first epoch from which every later similarity is >= ``threshold`` (None if even the last is not).

    >>> settled_epoch([10, 20, 30, 40], [0.95, 0.5, 0.92, 1.0], 0.9)
    30
    """
    settled = None
    for epoch, value in zip(reversed(list(epochs)), reversed(list(similarities)), strict=True):
        if value < threshold:
            break
        settled = epoch
    return settled


def _row(comparison: str, a: SynergySet, b: SynergySet, k: int, n_shuffles: int, seed: int) -> dict[str, Any]:
    res = synergy_similarity(a.synergies[:k], b.synergies[:k], n_shuffles=n_shuffles, seed=seed)
    return {
        "comparison": comparison,
        "a": a.label,
        "epoch_a": "" if a.epoch is None else a.epoch,
        "b": b.label,
        "epoch_b": "" if b.epoch is None else b.epoch,
        "n_joints": a.n_joints,
        "k": k,
        "similarity": res.similarity,
        "baseline_mean": res.baseline_mean,
        "baseline_p95": res.baseline_p95,
        "matched": " ".join(f"{v:.6f}" for v in res.matched),
    }


def compare_synergy_sets(
    groups: Sequence[list[SynergySet]],
    k: int | None = None,
    *,
    vaf_threshold: float = 0.90,
    n_shuffles: int = 200,
    seed: int = 0,
    out: str | os.PathLike[str] | None = None,
) -> tuple[list[dict[str, Any]], int]:
    """Rows of :data:`SIMILARITY_COLUMNS` for every group (a run's checkpoints, or one file) and pair of groups.

    ``k=None``: synergy files alone are compared at the k they were saved with (files saved with
    different k are refused: comparing them would drop synergies); otherwise the smallest k with VAF >=
    ``vaf_threshold`` of the first run's final set. Pairs of groups with different joint counts are
    skipped. Returns (rows, k); writes them to ``out`` if given.
    """
    if not groups or not all(groups):
        raise MotorsynergyError("nothing to compare", where="similarity", fix="pass runs or synergy files")
    if k is None:
        saved = {g[-1].label: g[-1].saved_k for g in groups}
        if all(v is not None for v in saved.values()):
            if len(set(saved.values())) > 1:
                raise MotorsynergyError(
                    "the files hold different numbers of synergies: "
                    + ", ".join(f"{label}: k = {v}" for label, v in saved.items()),
                    where="similarity", fix="choose the k to compare with --k (the files' extra synergies are "
                    "then left out, and the output says so)")
            k = int(next(iter(saved.values())))
        else:
            first = next(g[-1] for g in groups if g[-1].saved_k is None)
            k = smallest_k(first.vaf, vaf_threshold) or first.synergies.shape[0]
    for group in groups:
        have = group[-1].synergies.shape[0]
        if have < k:
            raise MotorsynergyError(
                f"{group[-1].label} has {have} synergies, {k} asked for",
                where="--k",
                fix=f"use --k <= {have} (or save more synergies in the file)",
            )
    rows = []
    for group in groups:
        final = group[-1]
        for item in group if len(group) > 1 else ():
            rows.append(_row("to-final", item, final, k, n_shuffles, seed))
    for ga, gb in itertools.combinations(groups, 2):
        if ga[-1].n_joints == gb[-1].n_joints:
            rows.append(_row("across-runs", ga[-1], gb[-1], k, n_shuffles, seed))
    if out is not None:
        write_csv(out, SIMILARITY_COLUMNS, rows)
    return rows, k
