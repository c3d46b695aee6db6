"""What one synergy decomposition holds (:class:`SynergyDecomposition`: VAF, R² under either definition, W, C,
rank-k reconstructions, areas, synergy counts) and the numerical helpers the decompositions share.

The decompositions themselves are in :mod:`motorsynergy.synergy.decompose`; docs/synergy.md has every formula.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.synergy.area import AreaRule, area_under_curve
from motorsynergy.synergy.criteria import SynergyCount, channel_vaf, synergy_count
from motorsynergy.synergy.nmf import NMFFit

__all__ = ["DEFINITIONS", "KINDS", "METHODS", "Definition", "Kind", "Method", "SynergyDecomposition",
           "cumulative_vaf", "flip_signs", "rounding_floor", "svd_wide"]

DEFINITIONS = ("reference", "vaf")
KINDS = ("spatial", "spatiotemporal", "temporal")
METHODS = ("pca", "nmf")
Definition = Literal["reference", "vaf"]
Kind = Literal["spatial", "spatiotemporal", "temporal"]
Method = Literal["pca", "nmf"]


def flip_signs(vectors: np.ndarray) -> np.ndarray:
    """Per row of ``vectors``, +1 or -1 making its largest-magnitude entry positive."""
    idx = np.argmax(np.abs(vectors), axis=1)
    signs = np.sign(vectors[np.arange(vectors.shape[0]), idx])
    signs[signs == 0] = 1.0
    return signs


def svd_wide(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Thin SVD of a wide matrix (n rows <= n columns) through its n x n Gram matrix.

    ``G = M M^T = U Λ U^T`` (eigh), then ``B = U^T M``: its rows are ``σ_i v_i^T``, so
    ``σ_i = ||B_i||`` and ``v_i = B_i / σ_i``. Taking σ from the projected rows (not from Λ) keeps
    small singular values accurate: an eigenvector error of order ε mixes in only ε·σ_1 per row,
    which changes σ_i² by ε²σ_1². Five to ten times faster than LAPACK's SVD for 10 x 12000.
    Tall matrices go to :func:`numpy.linalg.svd`.
    """
    n, cols = m.shape
    if n > cols:
        return np.linalg.svd(m, full_matrices=False)
    _, u = np.linalg.eigh(m @ m.T)
    u = u[:, ::-1]
    b = u.T @ m  # (n, cols), rows sigma_i v_i
    s = np.sqrt(np.einsum("ij,ij->i", b, b))
    order = np.argsort(-s, kind="stable")
    u, b, s = u[:, order], b[order], s[order]
    inverse = np.divide(1.0, s, out=np.zeros_like(s), where=s > 0)
    b *= inverse[:, None]  # b is a fresh array (fancy-indexed): rows become v_i in place
    return u, s, b


def rounding_floor(arr: np.ndarray) -> float:
    """Rounding floor of the total centred energy: ``size * (64 eps max|x|)²``; below it the data is constant."""
    peak = max(float(arr.max()), -float(arr.min()))  # max|x| without a temporary array
    return float(arr.size * (64.0 * np.finfo(np.float64).eps * peak) ** 2)


def cumulative_vaf(energies: np.ndarray, n_components: int, where: str, floor: float) -> np.ndarray:
    """VAF_k for k = 1..n_components from the per-component energies (sigma² or eigenvalues), descending."""
    padded = np.zeros(max(n_components, energies.shape[0]))
    padded[: energies.shape[0]] = energies
    total = padded.sum()
    if not total > floor:
        warnings.warn(
            f"{where}: the centred data is all zeros (constant joints), so VAF is undefined; R² is NaN",
            RuntimeWarning,
            stacklevel=3,
        )
        return np.full(n_components, np.nan)
    return np.minimum(np.cumsum(padded)[:n_components] / total, 1.0)


@dataclass(frozen=True, eq=False)
class SynergyDecomposition:
    r"""One decomposition and everything derived from it for k = 1..K.

    Attributes
    ----------
    kind : {"spatial", "spatiotemporal", "temporal"}
    vaf : ndarray of shape (K,)
        Cumulative variance accounted for, :math:`\mathrm{VAF}_k`.
    energies : ndarray of shape (r,)
        Squared singular values of the decomposed matrix (descending); their ratios give ``vaf``
        (empty for NMF).
    synergies : ndarray
        W. Spatiotemporal: shape (K, n_joints, n_steps), synergy k's waveform per joint (unit norm over
        all joints and steps). Spatial: shape (K, n_channels), unit-norm joint loadings. Temporal: shape
        (K, n_steps), unit-norm waveforms shared by every joint. NMF: the W of the K-synergy fit (NMF
        solutions are not nested; :meth:`factors` gives the fit for any k).
    activations : ndarray
        C. Spatiotemporal: shape (n_episodes, K), the amplitude of each synergy per episode
        (:math:`C = M V_K = U_K\Sigma_K`). Spatial: shape (n_episodes, n_steps, K), per sample.
        Temporal: shape (n_episodes, n_joints, K), per episode and joint.
    centred : ndarray of shape (n_episodes, n_steps, n_channels)
        The data as decomposed: spatiotemporal and temporal centred per episode and joint; spatial PCA
        centred per joint over all samples; NMF not centred (the non-negative data, sign-split if asked).
    method : {"pca", "nmf"}
    fits : tuple of NMFFit, optional
        NMF only: the fit for k = 1..K (iterations, convergence, restarts, seed, tolerance of each).
    """

    kind: Kind
    vaf: np.ndarray
    energies: np.ndarray
    synergies: np.ndarray
    activations: np.ndarray
    centred: np.ndarray
    method: Method = "pca"
    fits: tuple[NMFFit, ...] | None = None

    @property
    def n_components(self) -> int:
        return int(self.vaf.shape[0])

    def r2(self, definition: Definition = "reference") -> np.ndarray:
        """R² curve for k = 1..K under ``definition`` (``"reference"`` or ``"vaf"``)."""
        if definition == "vaf":
            return self.vaf.copy()
        if definition == "reference":
            if self.kind == "spatial":
                return self.vaf.copy()
            if self.kind == "temporal":  # the synergyTool's: residual over the spread about the time-sample means
                n, t, d = self.centred.shape
                rows = self.centred.transpose(0, 2, 1).reshape(n * d, t)
                spread = rows - rows.mean(axis=0)
                total = float(self.energies.sum())
                denominator = float(np.einsum("ij,ij->", spread, spread))
                if not denominator > 0:
                    return np.full_like(self.vaf, np.nan)
                return 1.0 - total * (1.0 - self.vaf) / denominator
            return 1.0 - np.sqrt(np.maximum(1.0 - self.vaf, 0.0))
        raise MotorsynergyError(
            f"unknown R² definition {definition!r}", where="definition", fix=f"use one of {DEFINITIONS}"
        )

    def area(self, definition: Definition = "reference", rule: AreaRule = "reference") -> float:
        """Area under :meth:`r2` over k = 1..K (by default with the weights of docs/reference.md, 'Simpson
        weights')."""
        return area_under_curve(self.r2(definition), rule)

    def _check_k(self, k: int, where: str) -> None:
        if not 0 <= k <= self.n_components or (self.method == "nmf" and k == 0):
            raise MotorsynergyError(
                f"k must lie in {0 if self.method == 'pca' else 1}..{self.n_components}, got {k}",
                where=where,
                fix="ask for at most as many components as were computed",
            )

    def factors(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(W, C) with k synergies: shapes as :attr:`synergies` and :attr:`activations` with K replaced by k."""
        self._check_k(k, "factors")
        if self.fits is not None:
            n, t, _ = self.centred.shape
            fit = self.fits[k - 1]
            return fit.synergies.copy(), fit.activations.reshape(n, t, k).copy()
        return self.synergies[:k].copy(), self.activations[..., :k].copy()

    def reconstruct(self, k: int) -> np.ndarray:
        r"""Rank-k reconstruction of :attr:`centred`, shape (n_episodes, n_steps, n_channels).

        Spatiotemporal: :math:`\hat M_k = M V_k V_k^\top`; spatial: :math:`\hat P_k = P W_k W_k^\top`;
        temporal: :math:`\hat M_k = M V_k V_k^\top` on the (episode, joint) x time rows; NMF: :math:`C_k W_k`.
        """
        self._check_k(k, "reconstruct")
        n, t, d = self.centred.shape
        if self.fits is not None:
            fit = self.fits[k - 1]
            return (fit.activations @ fit.synergies).reshape(n, t, d)
        if self.kind == "temporal":
            return (self.activations[..., :k] @ self.synergies[:k]).transpose(0, 2, 1)
        if self.kind == "spatiotemporal":
            time_major = self.synergies[:k].transpose(0, 2, 1).reshape(k, t * d)
            return (self.activations[:, :k] @ time_major).reshape(n, t, d)
        return self.activations[..., :k] @ self.synergies[:k]

    def channel_vaf(self) -> np.ndarray:
        """Per-channel VAF for k = 1..K, shape (K, n_channels) (:func:`.criteria.channel_vaf`)."""
        return np.stack([channel_vaf(self.centred, self.reconstruct(k)) for k in range(1, self.n_components + 1)])

    def synergy_count(self, vaf_threshold: float = 0.90, channel_threshold: float = 0.75) -> SynergyCount:
        """Number of synergies by total VAF, per-channel VAF and the knee (:mod:`.criteria`)."""
        return synergy_count(
            self.vaf, self.channel_vaf(), vaf_threshold=vaf_threshold, channel_threshold=channel_threshold
        )
