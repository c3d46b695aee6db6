r"""Where synergy-space synergies come from: a trained run's checkpoint, a synergy file, or a PCA of data.

:func:`synergy_basis` returns the keywords of ``motorsynergy.make(env_id, **basis)`` /
``SynergyActionWrapper``: ``synergies`` W (k, D), ``synergy_mean`` :math:`\mu` (D,) and ``synergy_scale``
s (k,), as plain lists (so they can live in a run's ``env_kwargs`` in ``run.json``).

* ``RUN[:EPOCH]``: the spatial PCA of the applied actions in ``RUN/rollouts/<EPOCH>.npz`` (default the
  last collected checkpoint; first 10 episodes, end-aligned): W = the first k loadings, :math:`\mu` = the
  mean action, :math:`s_i` = the largest |activation| of synergy i in those rollouts.
* ``FILE.npz`` written by ``synergy --type spatial --save-synergies``: its W (the first k of them for PCA;
  sign-split NMF synergies become signed vectors, positive minus negative part), its mean, and
  :math:`s_i = \max |C_{\cdot i}|`.
* an array (episodes, steps, joints) or (samples, joints): its spatial PCA, as for a run.

Actions are taken to be in the env's normalised units (true for every motorsynergy task: bounds [-1, 1]).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rundata import load_rollouts, require_rollout_files
from motorsynergy.synergy.criteria import smallest_k
from motorsynergy.synergy.decompose import spatial_synergy
from motorsynergy.synergy.preprocess import end_align

__all__ = ["parse_source", "synergy_basis"]


def parse_source(text: str) -> tuple[Path, int | None]:
    """``RUN[:EPOCH]`` -> (path, epoch or None); a trailing ``:<digits>`` is the epoch.

    >>> parse_source("results/exp/HC/sac/seed-1:300")
    (PosixPath('results/exp/HC/sac/seed-1'), 300)
    """
    match = re.fullmatch(r"(.*):(\d+)", text)
    if match and not Path(text).exists():
        return Path(match.group(1)), int(match.group(2))
    return Path(text), None


def _basis_of_data(x: np.ndarray, k: int | None, where: str) -> dict[str, Any]:
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 2:
        arr = arr[None]
    dec = spatial_synergy(arr, where=where)
    k = _choose_k(dec.vaf, k, dec.n_components, where)
    w, c = dec.factors(k)
    mean = arr.reshape(-1, arr.shape[2]).mean(axis=0)
    return _basis(w, mean, np.abs(c).reshape(-1, k).max(axis=0))


def _choose_k(vaf: np.ndarray, k: int | None, available: int, where: str) -> int:
    if k is None:
        return smallest_k(vaf, 0.90) or available
    if not 1 <= k <= available:
        raise MotorsynergyError(f"{k} synergies asked for, {available} available", where=where,
                                fix=f"use --k in 1..{available}")
    return k


def _basis(w: np.ndarray, mean: np.ndarray, scale: np.ndarray) -> dict[str, Any]:
    scale = np.where(scale > 0, scale, 1.0 / np.maximum(np.abs(w).max(axis=1), 1e-12))
    return {"synergies": w.tolist(), "synergy_mean": np.asarray(mean).tolist(), "synergy_scale": scale.tolist()}


def _rollouts_path(run: Path, epoch: int | None) -> Path:
    files = require_rollout_files(run)
    if epoch is None:
        return files[-1][1]
    chosen = dict(files).get(epoch)
    if chosen is None:
        raise MotorsynergyError(f"no rollouts of epoch {epoch}", where=str(run),
                                fix=f"use one of the collected epochs {[e for e, _ in files]}")
    return chosen


def synergy_basis(
    source: str | os.PathLike[str] | np.ndarray, k: int | None = None, *, n_episodes: int = 10
) -> dict[str, Any]:
    """Synergy-space keywords (``synergies``, ``synergy_mean``, ``synergy_scale``) from ``source``.

    ``k=None``: the smallest k with VAF >= 90 % (a file: all of its synergies).
    """
    if isinstance(source, np.ndarray):
        return _basis_of_data(source, k, "data")
    path, epoch = parse_source(str(source))
    if path.is_file() and path.suffix == ".npz" and epoch is None:
        from motorsynergy.synergy.tool import load_synergies

        saved = load_synergies(path)
        if saved["kind"] != "spatial":
            raise MotorsynergyError(f"the file holds {saved['kind']} synergies; synergy space needs spatial ones",
                                    where=str(path), fix="save them with `synergy --type spatial`")
        w, c, mean = saved["W"], saved["C"], saved["mean"]
        if saved["split"]:
            d = w.shape[1] // 2
            w, mean = w[:, :d] - w[:, d:], mean[:d] - mean[d:]
        if k is not None and k != w.shape[0] and saved["method"] != "pca":
            raise MotorsynergyError(f"the file holds an NMF fit with {w.shape[0]} synergies, {k} asked for",
                                    where=str(path), fix=f"save the NMF fit with --k {k}, or drop --k")
        k = _choose_k(saved["vaf"], k if k is not None else w.shape[0], w.shape[0], str(path))
        scale = np.abs(c).reshape(-1, c.shape[-1]).max(axis=0)[:k]
        return _basis(w[:k], mean, scale)
    if path.is_dir():
        ro_path = _rollouts_path(path, epoch)
        ro = load_rollouts(ro_path)
        n = min(n_episodes, ro.n_episodes)
        actions = end_align(np.asarray(ro.applied_actions)[:n], ro.lengths[:n])
        return _basis_of_data(actions, k, str(ro_path))
    raise MotorsynergyError("not a run folder or a synergy .npz file", where=str(source),
                            fix="pass RUN[:EPOCH] (a run with collected rollouts) or FILE.npz (synergy "
                            "--save-synergies)")
