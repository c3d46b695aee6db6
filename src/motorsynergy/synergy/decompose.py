r"""Spatiotemporal, spatial and temporal synergies (PCA/SVD), and spatial NMF synergies (docs/reference.md,
'Spatiotemporal synergy', 'Spatial synergy').

The PCA/SVD functions take windowed (and, for spatiotemporal, usually phase-aligned) data of shape
(n_episodes, n_steps, n_joints), compute **one** SVD / eigendecomposition, and derive from it every
component count k at once: the cumulative VAF, the R² curve under either definition, synergies W,
activations C and rank-k reconstructions. Signs are fixed so that the largest-magnitude entry of every
synergy is positive (results are deterministic). Inputs are never modified. ``spatial_synergy(...,
method="nmf")`` fits one non-negative factorisation per k instead (:mod:`motorsynergy.synergy.nmf`), since
NMF solutions are not nested.

R² definitions (see ``docs/synergy.md``):

* ``"vaf"`` -- the standard variance accounted for,
  :math:`\mathrm{VAF}_k = \sum_{i\le k}\sigma_i^2 / \sum_i \sigma_i^2`
  (equivalently :math:`1 - \lVert M - \hat M_k\rVert_F^2 / \lVert M\rVert_F^2`).
* ``"reference"`` -- the numbers of the papers' CSV files: spatiotemporal
  :math:`1 - \sqrt{1 - \mathrm{VAF}_k}` (the reference used unsquared Frobenius norms), spatial
  :math:`\mathrm{VAF}_k` (the reference used squared norms there).
"""

from __future__ import annotations

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.synergy.decomposition import (
    DEFINITIONS,
    KINDS,
    METHODS,
    Definition,
    Kind,
    Method,
    SynergyDecomposition,
    cumulative_vaf,
    flip_signs,
    rounding_floor,
    svd_wide,
)
from motorsynergy.synergy.nmf import nmf, split_signs
from motorsynergy.synergy.preprocess import check_episodes

__all__ = [
    "DEFINITIONS",
    "KINDS",
    "METHODS",
    "Definition",
    "Kind",
    "Method",
    "SynergyDecomposition",
    "spatial_synergy",
    "spatiotemporal_synergy",
    "temporal_synergy",
]


def components_asked(n_components: int | None, cap: int, what: str, why: str, where: str) -> int:
    """K, the components to fit: ``cap`` by default, else ``n_components``, refused outside 1..cap."""
    k = cap if n_components is None else int(n_components)
    if not 1 <= k <= cap:
        raise MotorsynergyError(f"{k} {what} asked for, but {why}", where=where,
                                fix=f"use n_components in 1..{cap}")
    return k


def spatiotemporal_synergy(
    x: np.ndarray, n_components: int | None = None, *, where: str = "data"
) -> SynergyDecomposition:
    r"""Spatiotemporal synergies of windowed episodes (docs/reference.md, 'Spatiotemporal synergy') from one SVD.

    Parameters
    ----------
    x : ndarray of shape (n_episodes, n_steps, n_joints)
        Windowed (usually phase-aligned, :func:`~motorsynergy.synergy.preprocess.phase_align`) episodes.
    n_components : int, optional
        K, the largest component count; default ``n_episodes - 1`` (the trivial k = N point, R² = 1,
        is dropped as in the reference, where K = 9 for 10 episodes).

    Notes
    -----
    Each episode is centred per joint, :math:`\tilde x_{l,t,d} = x_{l,t,d} - \bar x_{l,\cdot,d}`,
    and laid out joint-major: :math:`M_{l,\,dT+t} = \tilde x_{l,t,d}`, :math:`M \in \mathbb R^{N \times DT}`.
    Columns (across episodes) are **not** centred (as sklearn's TruncatedSVD). With singular values
    :math:`\sigma_i` of M, :math:`\mathrm{VAF}_k = \sum_{i\le k}\sigma_i^2/\sum_i\sigma_i^2`; the
    reference R² is
    :math:`1 - \lVert M - \hat M_k\rVert_F / \lVert M\rVert_F = 1 - \sqrt{1-\mathrm{VAF}_k}`.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 50, endpoint=False)
    >>> x = np.stack([a * np.outer(np.sin(t), [1.0, -2.0, 0.5]) for a in (1.0, -0.5, 2.0)])
    >>> spatiotemporal_synergy(x).vaf.round(12).tolist()  # one waveform, scaled per episode
    [1.0, 1.0]
    >>> spatiotemporal_synergy(x).r2("reference").round(12).tolist()
    [1.0, 1.0]
    """
    arr = check_episodes(x, where=where)
    n, t, d = arr.shape
    k_max = n - 1 if n_components is None else int(n_components)
    if n < 2 and n_components is None:
        raise MotorsynergyError(
            f"spatiotemporal synergies need at least 2 episodes, got {n}",
            where=where,
            fix="collect more episodes, or use the spatial synergy",
        )
    if k_max < 1 or k_max > n:
        raise MotorsynergyError(
            f"{k_max} spatiotemporal components asked for, but there are {n} episodes (at most {n})",
            where=where,
            fix=f"use n_components <= {n} (analyze: --n-components; default n_episodes - 1), "
            "or collect more episodes",
        )
    # Per-episode, per-joint centring; the time mean as a batched BLAS product (faster than .mean(axis=1)).
    centred = arr - np.full((1, t), 1.0 / t) @ arr
    # M's columns in memory order (time-major, t*D + d). A column permutation changes neither the singular
    # values nor U; the joint-major V of the reference is the same numbers reordered, exposed as a view below.
    u, s, vt = svd_wide(centred.reshape(n, t * d))
    energies = s**2
    vaf = cumulative_vaf(energies, k_max, where, rounding_floor(arr))
    k_svd = min(k_max, vt.shape[0])
    signs = flip_signs(vt[:k_svd])
    v_k = vt[:k_svd] * signs[:, None]
    if k_svd < k_max:  # more components than the rank allows: zero synergies
        v_k = np.concatenate([v_k, np.zeros((k_max - k_svd, t * d))])
    c_k = np.zeros((n, k_max))
    c_k[:, :k_svd] = u[:, :k_svd] * (s[:k_svd] * signs)[None, :]
    return SynergyDecomposition(
        kind="spatiotemporal",
        vaf=vaf,
        energies=energies,
        synergies=v_k.reshape(k_max, t, d).transpose(0, 2, 1),  # (K, D, T) view of the time-major rows
        activations=c_k,
        centred=centred,
    )


def spatial_synergy(
    x: np.ndarray,
    n_components: int | None = None,
    *,
    method: Method = "pca",
    split: bool = False,
    restarts: int = 10,
    seed: int = 0,
    tol: float = 1e-4,
    max_iter: int = 500,
    where: str = "data",
) -> SynergyDecomposition:
    r"""Spatial synergies of windowed episodes (docs/reference.md, 'Spatial synergy'): PCA from one
    eigendecomposition, or NMF.

    Parameters
    ----------
    x : ndarray of shape (n_episodes, n_steps, n_joints)
    n_components : int, optional
        K; default and maximum ``n_joints`` (R²(D) = 1); with ``split``, ``2 * n_joints`` channels.
    method : {"pca", "nmf"}
        ``"nmf"``: one non-negative factorisation of the pooled, **uncentred** samples per k = 1..K
        (:func:`motorsynergy.synergy.nmf.nmf`), VAF :math:`1-\\lVert X-C_kW_k\\rVert_F^2/\\lVert X\\rVert_F^2`.
        Negative data is refused unless ``split``.
    split : bool
        NMF only: split every channel into its positive and negative parts first
        (:func:`~motorsynergy.synergy.nmf.split_signs`), for signed signals such as joint actions.
    restarts, seed, tol, max_iter
        NMF only: random restarts per k, their seed, the convergence tolerance and the iteration cap.

    Notes
    -----
    The pooled matrix :math:`P \in \mathbb R^{NT\times D}`, :math:`P_{lT+t,d} = x_{l,t,d} - \mu_d`
    (:math:`\mu_d` the mean over all NT samples), gives :math:`\mathrm{VAF}_k = \sum_{i\le k}\lambda_i /
    \sum_i\lambda_i` with :math:`\lambda` the eigenvalues of :math:`P^\top P` (PCA's cumulative
    explained-variance ratio, any ddof). The order of samples does not matter, so a phase roll does
    not change the result.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> sources = rng.normal(size=(4, 100, 1))
    >>> x = sources * np.array([1.0, 2.0, -1.0])  # one synergy drives all three joints
    >>> spatial_synergy(x).vaf.round(12).tolist()
    [1.0, 1.0, 1.0]
    """
    arr = check_episodes(x, where=where)
    if method == "nmf":
        return _spatial_nmf(arr, n_components, split, restarts, seed, tol, max_iter, where)
    if method != "pca":
        raise MotorsynergyError(f"unknown method {method!r}", where=where, fix=f"use one of {METHODS}")
    if split:
        raise MotorsynergyError(
            "split applies to NMF only", where=where, fix="pass method='nmf', or drop split (--split-signs)"
        )
    n, t, d = arr.shape
    k_max = components_asked(n_components, d, "spatial components", f"the data has {d} joints", where)
    pooled = arr.reshape(n * t, d)
    pooled = pooled - np.full(n * t, 1.0 / (n * t)) @ pooled  # per-joint mean (BLAS: faster than .mean(0))
    eigvals, eigvecs = np.linalg.eigh(pooled.T @ pooled)  # ascending
    eigvals = np.maximum(eigvals[::-1], 0.0)
    w = eigvecs[:, ::-1].T  # (d, d), rows = loadings, descending
    w = w * flip_signs(w)[:, None]
    vaf = cumulative_vaf(eigvals, k_max, where, rounding_floor(arr))
    w_k = w[:k_max]
    return SynergyDecomposition(
        kind="spatial",
        vaf=vaf,
        energies=eigvals,
        synergies=w_k,
        activations=(pooled @ w_k.T).reshape(n, t, k_max),
        centred=pooled.reshape(n, t, d),
    )


def _spatial_nmf(
    arr: np.ndarray,
    n_components: int | None,
    split: bool,
    restarts: int,
    seed: int,
    tol: float,
    max_iter: int,
    where: str,
) -> SynergyDecomposition:
    """Spatial NMF synergies: one fit per k of the pooled (N*T, D) samples, uncentred."""
    data = split_signs(arr) if split else arr
    n, t, d = data.shape
    k_max = components_asked(n_components, d, "NMF synergies", f"the data has {d} channels", where)
    pooled = data.reshape(n * t, d)
    fits = tuple(
        nmf(pooled, k, restarts=restarts, seed=seed, tol=tol, max_iter=max_iter, where=where)
        for k in range(1, k_max + 1)
    )
    last = fits[-1]
    return SynergyDecomposition(
        kind="spatial",
        vaf=np.array([f.vaf for f in fits]),
        energies=np.zeros(0),
        synergies=last.synergies,
        activations=last.activations.reshape(n, t, k_max),
        centred=data,
        method="nmf",
        fits=fits,
    )


def temporal_synergy(
    x: np.ndarray, n_components: int | None = None, *, where: str = "data"
) -> SynergyDecomposition:
    r"""Temporal synergies (the synergyTool's third type): waveforms shared by every joint and episode.

    Parameters
    ----------
    x : ndarray of shape (n_episodes, n_steps, n_joints)
    n_components : int, optional
        K; default and maximum ``min(n_episodes * n_joints, n_steps)``.

    Notes
    -----
    Each episode is centred per joint as in the spatiotemporal case, and every (episode, joint) series
    becomes a row: :math:`M \in \mathbb R^{ND\times T}`, :math:`M_{lD+d,\,t} = \tilde x_{l,t,d}`. With
    :math:`M = U\Sigma V^\top`, the synergies are the rows of :math:`V_K^\top` (unit-norm time courses),
    the activations :math:`U_K\Sigma_K` (one weight per episode, joint and synergy), and
    :math:`\mathrm{VAF}_k = \sum_{i\le k}\sigma_i^2/\sum_i\sigma_i^2`. The ``"reference"`` R² is the
    synergyTool's, :math:`1 - \lVert M-\hat M_k\rVert_F^2/\lVert M - \mathbf 1\bar m^\top\rVert_F^2`
    with :math:`\bar m` the mean row (it can be negative for small k).

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    >>> x = np.sin(t)[None, :, None] * np.array([[[1.0, -2.0]], [[0.5, 3.0]]])  # one time course
    >>> temporal_synergy(x, 2).vaf.round(12).tolist()
    [1.0, 1.0]
    """
    arr = check_episodes(x, where=where)
    n, t, d = arr.shape
    k_cap = min(n * d, t)
    k_max = components_asked(n_components, k_cap, "temporal components",
                             f"at most min(episodes x joints, steps) = {k_cap} exist", where)
    centred = arr - np.full((1, t), 1.0 / t) @ arr
    rows = centred.transpose(0, 2, 1).reshape(n * d, t)
    u, s, vt = svd_wide(rows)
    energies = s**2
    vaf = cumulative_vaf(energies, k_max, where, rounding_floor(arr))
    k_svd = min(k_max, vt.shape[0])
    signs = flip_signs(vt[:k_svd])
    w = np.zeros((k_max, t))
    w[:k_svd] = vt[:k_svd] * signs[:, None]
    c = np.zeros((n * d, k_max))
    c[:, :k_svd] = u[:, :k_svd] * (s[:k_svd] * signs)[None, :]
    return SynergyDecomposition(
        kind="temporal",
        vaf=vaf,
        energies=energies,
        synergies=w,
        activations=c.reshape(n, d, k_max),
        centred=centred,
    )
