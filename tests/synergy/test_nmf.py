"""NMF synergies: planted synergies recovered, the scikit-learn cross-check, refusals, sign split, settings."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from motorsynergy.errors import MotorsynergyError
from motorsynergy.synergy import spatial_synergy, synergy_similarity
from motorsynergy.synergy.nmf import nmf, split_signs


def _planted(seed: int = 0, n: int = 4, t: int = 400, d: int = 8, k: int = 3, noise: float = 0.0):
    rng = np.random.default_rng(seed)
    w = rng.uniform(size=(k, d)) ** 3  # peaked, non-negative, not orthogonal
    c = rng.exponential(size=(n * t, k))
    x = c @ w + noise * rng.uniform(size=(n * t, d))
    return x.reshape(n, t, d), w


def test_nmf_recovers_planted_synergies_up_to_permutation_and_scale():
    x, w = _planted()
    dec = spatial_synergy(x, 3, method="nmf", restarts=4, seed=3, tol=1e-6, max_iter=2000)
    w3, c3 = dec.factors(3)
    assert w3.shape == (3, 8) and c3.shape == (4, 400, 3)
    assert (w3 >= 0).all() and (c3 >= 0).all()
    np.testing.assert_allclose(np.linalg.norm(w3, axis=1), 1.0)
    sim = synergy_similarity(w3, w * np.array([[2.0], [0.5], [7.0]]))  # scaled planted synergies
    assert sim.similarity >= 0.99, sim
    assert sim.similarity > sim.baseline_p95
    assert dec.vaf[2] > 0.9999  # noiseless rank-3 data
    assert dec.vaf[0] < dec.vaf[1] < dec.vaf[2] and dec.n_components == 3
    assert dec.fits[2].converged and dec.fits[2].n_iter <= 2000


def test_nmf_matches_scikit_learn_cd_solver():
    """Our HALS against scikit-learn's coordinate-descent NMF (same objective), best of the same restarts."""
    from sklearn.decomposition import NMF

    x, _ = _planted(seed=1, t=100, noise=0.3)
    pooled = x.reshape(-1, x.shape[-1])
    xx = float((pooled**2).sum())
    for k in (2, 4):
        ours = nmf(pooled, k, restarts=3, seed=0, tol=1e-6, max_iter=1000)
        best, best_w = np.inf, None
        for seed in range(3):
            model = NMF(n_components=k, init="random", solver="cd", tol=1e-6, max_iter=1000, random_state=seed)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                c = model.fit_transform(pooled)
            loss = float(((pooled - c @ model.components_) ** 2).sum())
            if loss < best:
                best, best_w = loss, model.components_
        assert ours.vaf == pytest.approx(1.0 - best / xx, abs=2e-4)
        assert synergy_similarity(ours.synergies, best_w, n_shuffles=10).similarity > 0.98


def test_nmf_is_deterministic_and_reports_its_settings():
    x, _ = _planted(seed=2)
    a = nmf(x.reshape(-1, 8), 2, restarts=3, seed=11, tol=1e-5, max_iter=50)
    b = nmf(x.reshape(-1, 8), 2, restarts=3, seed=11, tol=1e-5, max_iter=50)
    np.testing.assert_array_equal(a.synergies, b.synergies)
    assert (a.restarts, a.seed, a.tol, a.max_iter) == (3, 11, 1e-5, 50)
    capped = nmf(x.reshape(-1, 8), 3, restarts=2, seed=0, tol=1e-12, max_iter=3)
    assert capped.n_iter == 3 and not capped.converged


def test_nmf_refuses_negative_input_and_split_makes_it_usable():
    rng = np.random.default_rng(0)
    signed = rng.normal(size=(3, 100, 4))
    with pytest.raises(MotorsynergyError, match="non-negative"):
        spatial_synergy(signed, method="nmf")
    dec = spatial_synergy(signed, method="nmf", split=True, restarts=2, max_iter=100)
    assert dec.centred.shape == (3, 100, 8) and dec.n_components == 8
    parts = split_signs(signed)
    np.testing.assert_array_equal(parts[..., :4] - parts[..., 4:], signed)
    assert (parts >= 0).all()
    with pytest.raises(MotorsynergyError, match="NMF only"):
        spatial_synergy(signed, split=True)


def test_nmf_vaf_is_the_uncentred_reconstruction_error():
    x, _ = _planted(seed=4, noise=0.5)
    dec = spatial_synergy(x, 3, method="nmf", restarts=2, max_iter=200)
    for k in (1, 2, 3):
        resid = dec.centred - dec.reconstruct(k)
        assert dec.vaf[k - 1] == pytest.approx(1.0 - (resid**2).sum() / (x**2).sum(), rel=1e-12)
    assert dec.r2("reference").tolist() == dec.vaf.tolist()
