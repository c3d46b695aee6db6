r"""Non-negative matrix factorisation (NMF) for muscle-synergy style analyses, in numpy.

Muscle-synergy (EMG) research writes a non-negative recording :math:`X \in \mathbb R_{\ge 0}^{n\times d}`
(n samples, d channels) as :math:`X \approx C W` with non-negative activations
:math:`C \in \mathbb R_{\ge 0}^{n\times k}` and non-negative synergies
:math:`W \in \mathbb R_{\ge 0}^{k\times d}`,
minimising :math:`\lVert X - CW\rVert_F^2`. The fit here is HALS (hierarchical alternating least squares,
Cichocki & Phan 2009): each row of W and each column of C in turn gets its exact non-negative
least-squares update with the others fixed,

.. math::

    W_j \leftarrow \max\Bigl(0,\ W_j + \frac{(C^\top X)_j - (C^\top C)_j W}{(C^\top C)_{jj}}\Bigr),

.. math::

    C_{:j} \leftarrow \max\Bigl(\epsilon,\ C_{:j}
        + \frac{(XW^\top)_{:j} - C (WW^\top)_{:j}}{(WW^\top)_{jj}}\Bigr).

All random restarts run together as one batch of arrays (one matrix product per update for every restart),
in float32 (the updates are memory-bound; the objective and the returned factors are float64).
The objective is tracked from the small Gram matrices,
:math:`f = \lVert X\rVert_F^2 - 2\langle C^\top X, W\rangle + \langle C^\top C, WW^\top\rangle`,
and a restart has converged when its relative decrease per iteration, :math:`(f_{i-1} - f_i)/f_0`,
falls below ``tol``.
The restart with the lowest final objective is kept. ``benchmarks/bench_nmf.py`` measures this against
scikit-learn's coordinate-descent NMF (the same HALS updates, in Cython) on 10 x 1000 x 12 data and
``tests/synergy/test_nmf.py`` checks the two agree.

VAF is the uncentred one of EMG research, :math:`1 - \lVert X - CW\rVert_F^2 / \lVert X\rVert_F^2`.
Synergies are returned with unit-norm rows (the scale moved into C) and sorted by the energy of
their contribution, :math:`\lVert C_{:j}\rVert\,\lVert W_j\rVert`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motorsynergy.errors import MotorsynergyError

__all__ = ["NMFFit", "check_nonnegative", "nmf", "split_signs"]

_EPS = 1e-12  # floor of C: keeps a column from dying at exactly 0 (HALS can then never revive it)


@dataclass(frozen=True, eq=False)
class NMFFit:
    r"""One NMF fit :math:`X \approx CW` (the best of its restarts).

    Attributes
    ----------
    synergies : ndarray of shape (k, d)
        W, non-negative, unit-norm rows, sorted by contribution.
    activations : ndarray of shape (n, k)
        C, non-negative.
    vaf : float
        :math:`1 - \lVert X - CW\rVert_F^2 / \lVert X\rVert_F^2`.
    n_iter : int
        Iterations run (the same for every restart: they stop together).
    converged : bool
        Whether every restart met ``tol`` before ``max_iter``.
    restart : int
        Index of the kept restart.
    tol, max_iter, restarts, seed
        The settings used, so that a result says how it was obtained.
    """

    synergies: np.ndarray
    activations: np.ndarray
    vaf: float
    n_iter: int
    converged: bool
    restart: int
    tol: float
    max_iter: int
    restarts: int
    seed: int


def check_nonnegative(x: np.ndarray, *, where: str = "data") -> None:
    """Raise a clear error when ``x`` has a negative entry (NMF is defined for non-negative data only)."""
    low = float(np.min(x))
    if low < 0:
        raise MotorsynergyError(
            f"NMF needs non-negative data, but the minimum is {low:.6g} "
            f"({int((x < 0).sum())} negative values)",
            where=where,
            fix="for signed signals (joint actions) split every channel into its positive and negative parts "
            "(split_signs=True, CLI --split-signs), or use the PCA method",
        )


def split_signs(x: np.ndarray) -> np.ndarray:
    """Each channel split into its positive and negative parts: ``[max(x, 0), max(-x, 0)]`` on the last axis.

    The usual way to apply NMF to signed signals: channel ``d`` becomes channels ``d`` (the positive part)
    and ``D + d`` (the magnitude of the negative part), so ``x = out[..., :D] - out[..., D:]``.

    >>> split_signs(np.array([[1.0, -2.0]])).tolist()
    [[1.0, 0.0, 0.0, 2.0]]
    """
    return np.concatenate([np.maximum(x, 0.0), np.maximum(-x, 0.0)], axis=-1)


def _hals(x: np.ndarray, ct: np.ndarray, w: np.ndarray, tol: float, max_iter: int):
    """Batched HALS on restarts ``ct`` = C^T (R, k, n) and ``w`` (R, k, d).

    C is held transposed so that every column update works on contiguous memory. Returns C^T, W, the
    final objectives (R,), the iteration count and whether every restart met ``tol``.
    """
    r, k, n = ct.shape
    xt = np.ascontiguousarray(x.T)  # (d, n)
    xx = float(np.einsum("ij,ij->", x, x, dtype=np.float64))
    f0 = prev = f = None
    converged = False
    n_iter = 0
    for n_iter in range(1, max_iter + 1):  # noqa: B007 - n_iter is reported
        # C update: P = W X^T (C^T's right-hand sides), Q = W W^T.
        p = (w.reshape(r * k, -1) @ xt).reshape(r, k, n)  # one GEMM for every restart
        q = np.matmul(w, w.transpose(0, 2, 1))  # (R, k, k)
        for j in range(k):
            qjj = np.maximum(q[:, j, j], _EPS)[:, None]
            row = ct[:, j]
            row += (p[:, j] - np.matmul(q[:, j : j + 1], ct)[:, 0]) / qjj
            np.maximum(row, _EPS, out=row)
        # W update: A = C^T C, B = C^T X.
        a = np.matmul(ct, ct.transpose(0, 2, 1))  # (R, k, k)
        b = (ct.reshape(r * k, n) @ x).reshape(r, k, -1)  # (R, k, d)
        for j in range(k):
            ajj = np.maximum(a[:, j, j], _EPS)[:, None]
            w[:, j] = np.maximum(w[:, j] + (b[:, j] - np.matmul(a[:, j : j + 1], w)[:, 0]) / ajj, 0.0)
        ww = np.matmul(w, w.transpose(0, 2, 1))
        f = (
            xx
            - 2.0 * np.einsum("rkd,rkd->r", b, w, dtype=np.float64)
            + np.einsum("rij,rij->r", a, ww, dtype=np.float64)
        )
        if f0 is None:
            f0 = np.maximum(f, _EPS * max(xx, 1.0))
        elif np.all((prev - f) / f0 < tol):
            converged = True
            break
        prev = f
    return ct, w, np.maximum(f, 0.0), n_iter, converged


def _unit_synergies(c: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(W with unit rows, C scaled so that CW is unchanged, the order of decreasing activation norm)``."""
    norms = np.sqrt(np.einsum("kd,kd->k", w, w))
    live = norms > 0
    w_unit = np.zeros_like(w)
    w_unit[live] = w[live] / norms[live, None]
    c_scaled = c * norms[None, :]
    order = np.argsort(-np.sqrt(np.einsum("nk,nk->k", c_scaled, c_scaled)), kind="stable")
    return w_unit, c_scaled, order


def nmf(
    x: np.ndarray,
    k: int,
    *,
    restarts: int = 10,
    seed: int = 0,
    tol: float = 1e-4,
    max_iter: int = 500,
    where: str = "data",
) -> NMFFit:
    r"""Fit :math:`X \approx CW` with k non-negative synergies, best of ``restarts`` random starts.

    Parameters
    ----------
    x : ndarray of shape (n_samples, n_channels), non-negative
    k : int
        Number of synergies, 1..n_channels.
    restarts : int
        Random initialisations (entries :math:`\sqrt{\bar X/k}\,|z|`, :math:`z\sim N(0,1)`, as scikit-learn's
        ``init="random"``), all fitted; the lowest objective wins.
    seed : int
        Seed of the initialisations (``numpy.random.default_rng(seed)``): same seed, same result.
    tol, max_iter
        Stop when every restart's relative objective decrease per iteration is below ``tol``, or after
        ``max_iter`` iterations (then ``converged`` is False).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> w = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    >>> fit = nmf(rng.uniform(size=(200, 2)) @ w, 2, restarts=3)
    >>> round(fit.vaf, 4), fit.converged  # exact rank-2 data; tol 1e-4 stops at VAF 0.99999
    (1.0, True)
    """
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim != 2 or 0 in arr.shape:
        raise MotorsynergyError(f"NMF needs a non-empty 2-D array, got shape {arr.shape}", where=where)
    check_nonnegative(arr, where=where)
    n, d = arr.shape
    if not 1 <= k <= d:
        raise MotorsynergyError(
            f"{k} NMF synergies asked for, but the data has {d} channels", where=where, fix=f"use k in 1..{d}"
        )
    if restarts < 1 or max_iter < 1 or not tol > 0:
        raise MotorsynergyError(
            f"restarts={restarts}, max_iter={max_iter}, tol={tol}",
            where=where,
            fix="use restarts >= 1, max_iter >= 1 and tol > 0",
        )
    xx = float(np.einsum("ij,ij->", arr, arr))
    if not xx > 0:
        raise MotorsynergyError("the data is all zeros: NMF (and VAF) is undefined", where=where)
    rng = np.random.default_rng(seed)
    scale = np.sqrt(arr.mean() / k)
    c0 = scale * np.abs(rng.standard_normal((restarts, n, k)))
    w0 = scale * np.abs(rng.standard_normal((restarts, k, d)))
    # The iterations run in float32 (twice as fast, memory-bound); objectives and the result in float64.
    ct, w, objective, n_iter, converged = _hals(
        arr.astype(np.float32),
        np.ascontiguousarray(c0.transpose(0, 2, 1), dtype=np.float32),
        w0.astype(np.float32),
        tol,
        max_iter,
    )
    best = int(np.argmin(objective))
    w_unit, c_scaled, order = _unit_synergies(ct[best].T.astype(np.float64), w[best].astype(np.float64))
    residual = arr - c_scaled @ w_unit
    return NMFFit(
        synergies=w_unit[order],
        activations=c_scaled[:, order],
        vaf=float(1.0 - np.einsum("ij,ij->", residual, residual) / xx),
        n_iter=int(n_iter),
        converged=bool(converged),
        restart=best,
        tol=float(tol),
        max_iter=int(max_iter),
        restarts=int(restarts),
        seed=int(seed),
    )
