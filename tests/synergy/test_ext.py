"""Synergy criteria, matched similarity and temporal synergies against independent computations."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from motorsynergy.cli import main
from motorsynergy.errors import MotorsynergyError
from motorsynergy.synergy import spatial_synergy, spatiotemporal_synergy, synergy_similarity, temporal_synergy
from motorsynergy.synergy.criteria import knee, smallest_k, synergy_count
from motorsynergy.synergy.similarity import match_synergies
from motorsynergy.synergy.tool import load_synergies


def test_criteria_on_curves_with_known_answers():
    curve = np.array([0.3, 0.6, 0.9, 0.92, 0.94, 0.96])
    assert smallest_k(curve, 0.9) == 3
    assert smallest_k(curve, 0.95) == 6
    assert smallest_k(curve, 0.97) is None
    assert knee(curve) == 3  # the corner of a piecewise-linear curve
    assert knee(np.linspace(0.1, 1.0, 6)) is None  # a straight line has no knee
    assert knee(np.array([0.5, 1.0])) is None  # too short
    channel = np.array([[0.9, 0.1], [0.9, 0.5], [0.95, 0.8], [1, 0.8], [1, 0.9], [1, 1]])
    count = synergy_count(curve, channel)
    assert (count.vaf, count.channel_vaf, count.knee) == (3, 3, 3)
    assert synergy_count(curve, channel, channel_threshold=0.85).channel_vaf == 5


def test_per_channel_vaf_criterion_on_data():
    """A loud and a quiet independent channel: one PC gives 99 % VAF but explains nothing of the quiet one."""
    rng = np.random.default_rng(0)
    s = rng.standard_normal((4, 500, 2))
    s -= s.reshape(-1, 2).mean(0)
    q, _ = np.linalg.qr(s.reshape(-1, 2))  # exactly uncorrelated, unit-norm columns
    x = (q * np.array([10.0, 1.0])).reshape(4, 500, 2)
    dec = spatial_synergy(x)
    np.testing.assert_allclose(dec.vaf, [100 / 101, 1.0])
    np.testing.assert_allclose(dec.channel_vaf(), [[1.0, 0.0], [1.0, 1.0]], atol=1e-12)
    count = dec.synergy_count()
    assert (count.vaf, count.channel_vaf) == (1, 2)


def test_similarity_of_permuted_scaled_copy_is_one():
    rng = np.random.default_rng(1)
    w = rng.standard_normal((5, 12))
    copy = (w * rng.uniform(0.1, 10, size=(5, 1)) * np.array([[1], [-1], [1], [-1], [1]]))[[3, 0, 4, 1, 2]]
    sim = synergy_similarity(w, copy)
    assert sim.similarity == pytest.approx(1.0, abs=1e-12)
    assert sim.permutation == (1, 3, 4, 0, 2)
    assert sim.baseline_p95 < 0.9


def test_similarity_of_independent_sets_is_near_the_shuffled_baseline():
    rng = np.random.default_rng(2)
    sims, bases = [], []
    for _ in range(20):
        res = synergy_similarity(rng.standard_normal((4, 12)), rng.standard_normal((4, 12)), n_shuffles=50)
        sims.append(res.similarity)
        bases.append(res.baseline_mean)
    assert abs(np.mean(sims) - np.mean(bases)) < 0.05
    assert 0.3 < np.mean(bases) < 0.8


def test_hungarian_matching_equals_brute_force():
    rng = np.random.default_rng(3)
    a, b = rng.standard_normal((5, 7)), rng.standard_normal((5, 7))
    cos = np.abs((a / np.linalg.norm(a, axis=1)[:, None]) @ (b / np.linalg.norm(b, axis=1)[:, None]).T)
    best = max(itertools.permutations(range(5)), key=lambda p: sum(cos[i, p[i]] for i in range(5)))
    perm, matched = match_synergies(a, b)
    assert tuple(perm) == best
    np.testing.assert_allclose(matched, [cos[i, best[i]] for i in range(5)])
    with pytest.raises(MotorsynergyError, match="cannot be compared"):
        synergy_similarity(a, rng.standard_normal((5, 6)))


def test_temporal_synergy_against_a_direct_svd():
    rng = np.random.default_rng(4)
    x = rng.standard_normal((3, 50, 4)).cumsum(axis=1)
    dec = temporal_synergy(x)
    centred = x - x.mean(axis=1, keepdims=True)
    m = centred.transpose(0, 2, 1).reshape(12, 50)  # rows = (episode, joint) series
    s = np.linalg.svd(m, compute_uv=False)
    assert dec.n_components == 12
    np.testing.assert_allclose(dec.vaf, np.cumsum(s**2)[:12] / (s**2).sum(), atol=1e-12)
    for k in (1, 5):
        resid = centred - dec.reconstruct(k)
        assert (resid**2).sum() / (m**2).sum() == pytest.approx(1 - dec.vaf[k - 1], abs=1e-12)
        spread = m - m.mean(axis=0)
        assert dec.r2("reference")[k - 1] == pytest.approx(1 - (resid**2).sum() / (spread**2).sum(), abs=1e-10)
    w, c = dec.factors(2)
    assert w.shape == (2, 50) and c.shape == (3, 4, 2)
    np.testing.assert_allclose(w @ w.T, np.eye(2), atol=1e-12)
    with pytest.raises(MotorsynergyError, match="temporal components"):
        temporal_synergy(x, 13)


def test_pca_factors_and_counts_for_every_type():
    rng = np.random.default_rng(5)
    x = rng.standard_normal((5, 60, 3))
    for dec in (spatial_synergy(x), spatiotemporal_synergy(x), temporal_synergy(x)):
        w, c = dec.factors(2)
        assert w.shape[0] == 2 and c.shape[-1] == 2
        count = dec.synergy_count(vaf_threshold=0.0, channel_threshold=0.0)
        assert count.vaf == 1 and count.channel_vaf == 1
        assert dec.channel_vaf().shape == (dec.n_components, 3)


def test_cli_saves_synergies_and_defaults_to_vaf(tmp_path, capsys):
    rng = np.random.default_rng(6)
    x = np.tanh(rng.standard_normal((5, 80, 4)).cumsum(axis=1) * 0.3) + 1.0  # positive: NMF applies too
    path = tmp_path / "rec.npy"
    np.save(path, x)
    out = tmp_path / "syn.npz"
    assert main(["synergy", str(path), "--type", "spatiotemporal", "--save-synergies", str(out), "--k", "2"]) == 0
    printed = capsys.readouterr().out
    assert "R² = vaf" in printed and "number of synergies: VAF >= 0.9" in printed
    saved = load_synergies(out)
    dec = spatiotemporal_synergy(x)
    assert saved["k"] == 2 and saved["kind"] == "spatiotemporal" and saved["method"] == "pca"
    np.testing.assert_allclose(saved["W"], dec.synergies[:2])
    np.testing.assert_allclose(saved["reconstruction"], dec.reconstruct(2))
    np.testing.assert_allclose(saved["data"] + saved["mean"][:, None, :], x)  # mean per episode and joint
    rows = (tmp_path / "rec.spatiotemporal.pca.synergy.csv").read_text().splitlines()
    assert rows[0] == "k,r2,vaf,r2_reference,min_channel_vaf"
    assert float(rows[1].split(",")[1]) == pytest.approx(dec.vaf[0], rel=1e-12)

    assert main(["synergy", str(path), "--type", "spatial", "--save-synergies", str(out)]) == 0
    saved, dec = load_synergies(out), spatial_synergy(x)
    assert saved["k"] == (dec.synergy_count().vaf or 4)
    np.testing.assert_allclose(saved["mean"], x.reshape(-1, 4).mean(0))
    np.testing.assert_allclose(saved["C"] @ saved["W"], dec.reconstruct(saved["k"]))

    assert main(["synergy", str(path), "--type", "spatial", "--method", "nmf", "--save-synergies", str(out),
                 "--k", "2", "--restarts", "2", "--max-iter", "50"]) == 0
    saved = load_synergies(out)
    assert saved["method"] == "nmf" and saved["W"].shape == (2, 4) and (saved["W"] >= 0).all()
    assert "iterations" in capsys.readouterr().out


def test_cli_nmf_refuses_negative_data_and_splits_on_request(tmp_path, capsys):
    path = tmp_path / "signed.npy"
    np.save(path, np.random.default_rng(7).standard_normal((2, 50, 3)))
    assert main(["synergy", str(path), "--type", "spatial", "--method", "nmf"]) == 2
    assert "non-negative" in capsys.readouterr().err
    assert main(["synergy", str(path), "--type", "spatial", "--method", "nmf", "--split-signs", "--restarts", "2",
                 "--max-iter", "30"]) == 0
    assert main(["synergy", str(path), "--type", "temporal", "--method", "nmf"]) == 2


def _synthetic_run(root, seed_name, w_final, epochs_random, epochs_final, rng):
    from motorsynergy.fileio import atomic_write_json
    from motorsynergy.rundata import Rollouts, rollout_path, run_dir, save_rollouts

    run = run_dir(root, "exp", "Body-v0", "sac", seed_name)
    atomic_write_json(run / "run.json", {"env_id": "Body-v0", "algo": "sac", "seed": seed_name})
    for epoch in range(1, epochs_random + epochs_final + 1):
        w = rng.standard_normal(w_final.shape) if epoch <= epochs_random else w_final
        actions = rng.standard_normal((4, 200, w.shape[0])) * np.array([3.0, 2.0, 1.5]) @ w
        actions += 0.01 * rng.standard_normal(actions.shape)
        ro = Rollouts(actions=actions, observations=np.zeros((4, 200, 1)), lengths=np.full(4, 200), epoch=epoch)
        save_rollouts(rollout_path(run, epoch * 10), ro)
    return run


def test_similarity_command_finds_settling_epoch_and_matching_seeds(tmp_path, capsys):
    import csv

    rng = np.random.default_rng(8)
    w = np.linalg.qr(rng.standard_normal((6, 3)))[0].T  # 3 orthonormal synergies of 6 joints
    _synthetic_run(tmp_path, 1, w, 2, 3, rng)  # settles at epoch 30
    _synthetic_run(tmp_path, 2, w[[2, 0, 1]] * -1.0, 1, 2, rng)  # the same synergies, permuted, flipped
    out = tmp_path / "sim.csv"
    assert main(["similarity", str(tmp_path / "exp"), "--k", "3", "--shuffles", "20", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    with open(out, newline="") as handle:
        rows = list(csv.DictReader(handle))
    first = [r for r in rows if r["comparison"] == "to-final" and r["a"].endswith("seed-1")]
    assert [int(r["epoch_a"]) for r in first] == [10, 20, 30, 40, 50]
    assert all(float(r["similarity"]) > 0.99 for r in first[2:])
    assert all(float(r["similarity"]) < 0.95 for r in first[:2])
    assert "settled (>= 0.9 from then on) at epoch 30" in printed
    (across,) = [r for r in rows if r["comparison"] == "across-runs"]
    assert float(across["similarity"]) > 0.99 > float(across["baseline_p95"])
