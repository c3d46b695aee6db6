"""Synergy math against independent computations: numpy SVDs, the VAF identity, scipy 1.4's Simpson rule
written out, hand-built data with a known number of synergies, invariances, window rules, outliers."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.integrate import simpson

from motorsynergy import MotorsynergyError
from motorsynergy.rundata import Rollouts
from motorsynergy.synergy import (
    analysis_settings,
    analyze_array,
    analyze_checkpoint,
    area_under_curve,
    divergent_checkpoints,
    performance_indices,
    reference_simpson_weights,
    spatial_synergy,
    spatiotemporal_synergy,
)
from motorsynergy.synergy.preprocess import distance_window_length, end_align, phase_align, place_window
from motorsynergy.synergy.settings import AGENTS

RNG = np.random.default_rng(7)
X = np.tanh(RNG.normal(size=(10, 60, 5)).cumsum(axis=1) * 0.2)  # (episodes, steps, joints)


def _st_matrix(x):
    """M[l, d*T + t] = x[l, t, d] - mean_t x[l, :, d], built by hand."""
    n, t, d = x.shape
    m = np.empty((n, d * t))
    for l in range(n):
        for j in range(d):
            m[l, j * t : (j + 1) * t] = x[l, :, j] - x[l, :, j].mean()
    return m


# --- rank-k reconstructions and the VAF identity -----------------------------------------------


@pytest.mark.parametrize("k", [1, 3, 9])
def test_spatiotemporal_reconstruction_matches_numpy_svd(k):
    dec = spatiotemporal_synergy(X)
    m = _st_matrix(X)
    u, s, vt = np.linalg.svd(m)
    m_k = (u[:, :k] * s[:k]) @ vt[:k]
    n, t, d = X.shape
    got = dec.reconstruct(k).transpose(0, 2, 1).reshape(n, d * t)
    np.testing.assert_allclose(got, m_k, atol=1e-12)
    # the VAF identity and the reference (unsquared) R²
    resid = np.linalg.norm(m - m_k)
    assert dec.vaf[k - 1] == pytest.approx(1 - resid**2 / np.linalg.norm(m) ** 2, abs=1e-13)
    assert dec.r2("reference")[k - 1] == pytest.approx(1 - resid / np.linalg.norm(m), abs=1e-12)
    assert dec.vaf[k - 1] == pytest.approx(np.sum(s[:k] ** 2) / np.sum(s**2), abs=1e-13)
    np.testing.assert_allclose(
        dec.activations @ dec.synergies.reshape(9, d * t), u[:, :9] * s[:9] @ vt[:9], atol=1e-12
    )


@pytest.mark.parametrize("k", [1, 2, 5])
def test_spatial_reconstruction_matches_numpy_svd(k):
    dec = spatial_synergy(X)
    p = X.reshape(-1, 5) - X.reshape(-1, 5).mean(axis=0)
    _, _s, vt = np.linalg.svd(p, full_matrices=False)
    p_k = p @ vt[:k].T @ vt[:k]
    np.testing.assert_allclose(dec.reconstruct(k).reshape(-1, 5), p_k, atol=1e-12)
    assert dec.vaf[k - 1] == pytest.approx(1 - np.sum((p - p_k) ** 2) / np.sum(p**2), abs=1e-13)
    assert dec.r2("reference")[k - 1] == dec.vaf[k - 1]  # the reference spatial R² is squared: VAF
    np.testing.assert_allclose(np.abs(dec.synergies), np.abs(vt[: dec.n_components]), atol=1e-10)


def test_signs_are_deterministic_and_inputs_untouched():
    before = X.copy()
    a, b = spatiotemporal_synergy(X), spatiotemporal_synergy(-X)
    np.testing.assert_allclose(a.synergies, b.synergies, atol=1e-12)  # sign fixed by the largest entry
    np.testing.assert_allclose(a.activations, -b.activations, atol=1e-12)
    flat = a.synergies.reshape(a.n_components, -1)
    assert (flat[np.arange(flat.shape[0]), np.abs(flat).argmax(axis=1)] > 0).all()
    sp = spatial_synergy(X)
    assert (sp.synergies[np.arange(5), np.abs(sp.synergies).argmax(axis=1)] > 0).all()
    np.testing.assert_array_equal(X, before)


# --- the B.7 weights ----------------------------------------------------------------------------


def scipy14_simps_avg(y):
    """scipy 1.4.1 ``simps(y, x=1..N, even='avg')`` transcribed (uniform spacing h = 1)."""
    y = np.asarray(y, dtype=float)
    n = len(y)

    def basic_simps(start, stop):  # sum over i = start, start+2, ... < stop of (y_i + 4 y_{i+1} + y_{i+2}) / 3
        return sum((y[i] + 4 * y[i + 1] + y[i + 2]) / 3.0 for i in range(start, stop, 2))

    if n % 2 == 1:
        return basic_simps(0, n - 2)
    val = 0.5 * (y[-1] + y[-2])
    result = basic_simps(0, n - 3)
    val += 0.5 * (y[1] + y[0])
    result += basic_simps(1, n - 2)
    return result / 2.0 + val / 2.0


SPEC_TABLE_X12 = {
    2: [6, 6],
    3: [4, 16, 4],
    4: [5, 13, 13, 5],
    5: [4, 16, 8, 16, 4],
    6: [5, 13, 12, 12, 13, 5],
    7: [4, 16, 8, 16, 8, 16, 4],
    8: [5, 13, 12, 12, 12, 12, 13, 5],
    9: [4, 16, 8, 16, 8, 16, 8, 16, 4],
    10: [5, 13, *[12] * 6, 13, 5],
    12: [5, 13, *[12] * 8, 13, 5],
}


@pytest.mark.parametrize("n", range(2, 13))
def test_reference_weights_equal_scipy14_even_avg(n):
    expected = np.array([scipy14_simps_avg(np.eye(n)[i]) for i in range(n)])
    np.testing.assert_allclose(reference_simpson_weights(n), expected, atol=1e-15)
    if n in SPEC_TABLE_X12:
        np.testing.assert_allclose(reference_simpson_weights(n) * 12, SPEC_TABLE_X12[n], atol=1e-12)
    y = RNG.random(n)
    assert area_under_curve(y) == pytest.approx(scipy14_simps_avg(y), abs=1e-14)


def test_area_rules_by_name():
    y = np.array([0.55, 0.75, 0.86, 0.93, 0.98, 1.0])
    assert area_under_curve(y) == pytest.approx(4.3100, abs=1e-12)
    assert area_under_curve(y, "simpson") == pytest.approx(simpson(y, x=np.arange(1, 7)))
    assert area_under_curve(y, "simpson") == pytest.approx(4.3158, abs=1e-4)
    assert area_under_curve(y, "trapezoid") == pytest.approx(np.sum((y[1:] + y[:-1]) / 2))
    with pytest.raises(MotorsynergyError, match="unknown area rule"):
        area_under_curve(y, "midpoint")


# --- data with a known number of synergies, invariances -----------------------------------------


def test_two_spatial_waveforms_in_six_joints():
    t = np.linspace(0, 4 * np.pi, 300)
    w = RNG.normal(size=(2, 6))
    sources = np.stack([np.stack([np.sin(t + p), np.sign(np.cos(2 * t + p))], axis=1) for p in RNG.random(8) * 6])
    x = sources @ w  # (8, 300, 6) = 2 waveforms mixed into 6 joints
    dec = spatial_synergy(x)
    assert dec.vaf[1] == pytest.approx(1.0, abs=1e-12) and dec.vaf[0] < 0.99
    assert dec.area() == pytest.approx(reference_simpson_weights(6) @ dec.vaf)
    np.testing.assert_allclose(dec.reconstruct(2), dec.centred, atol=1e-10)


def test_two_spatiotemporal_synergies_in_six_joints():
    t = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    f1 = np.outer(np.sin(t), RNG.normal(size=6))
    f2 = np.outer(np.cos(3 * t), RNG.normal(size=6))
    x = np.stack([a * f1 + b * f2 for a, b in RNG.normal(size=(10, 2))])
    dec = spatiotemporal_synergy(x)
    assert dec.vaf[1] == pytest.approx(1.0, abs=1e-12) and dec.r2()[1] == pytest.approx(1.0, abs=1e-12)
    assert dec.vaf[0] < 0.99 and dec.r2()[0] < dec.vaf[0]  # 1 - sqrt(1 - v) < v
    assert dec.area() == pytest.approx(reference_simpson_weights(9) @ dec.r2("reference"))


def test_spatial_is_independent_of_phase_roll_and_scale():
    rolled = phase_align(X, 2)
    assert not np.allclose(rolled, X)
    np.testing.assert_allclose(spatial_synergy(rolled).vaf, spatial_synergy(X).vaf, atol=1e-13)
    for fn in (spatial_synergy, spatiotemporal_synergy):
        np.testing.assert_allclose(fn(X * 37.5).vaf, fn(X).vaf, atol=1e-13)
        np.testing.assert_allclose(fn(X * 1e-6).r2(), fn(X).r2(), atol=1e-12)
    # spatiotemporal: adding a per-episode, per-joint offset changes nothing (centring)
    np.testing.assert_allclose(
        spatiotemporal_synergy(X + RNG.normal(size=(10, 1, 5))).vaf, spatiotemporal_synergy(X).vaf, atol=1e-13
    )


def test_phase_align_rolls_to_first_argmax():
    x = np.zeros((2, 5, 2))
    x[0, :, 0] = [0, 3, 1, 3, 2]  # first maximum at 1
    x[1, :, 0] = [9, 0, 0, 0, 0]
    out = phase_align(x, 0)
    assert out[0, :, 0].tolist() == [3, 1, 3, 2, 0] and out[1, :, 0].tolist() == [9, 0, 0, 0, 0]
    with pytest.raises(MotorsynergyError, match="joint 5 does not exist"):
        phase_align(x, 5)


def test_constant_data_gives_nan_with_warning():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        dec = spatial_synergy(np.ones((3, 10, 2)))
    assert np.isnan(dec.vaf).all() and any("constant" in str(w.message) for w in caught)


# --- window rules (B.3) ------------------------------------------------------------------------


def test_distance_window_edge_cases():
    v = np.full(50, 2.0)
    assert distance_window_length(v, 10, 6.0) == 3  # 2+2+2 >= 6 at ell = 3
    assert distance_window_length(v, 10, 5.9) == 3
    assert distance_window_length(v, 10, 6.1) == 4
    assert distance_window_length(v, 10, 1e9) == 50 - 1 - 10  # never reached: capped at m - 1 - t_s
    assert distance_window_length(v, 10, -1.0) == 1
    # t_s = 0: D_0 = v_0 drops v_0 from the sum (the reference quirk)
    assert distance_window_length(np.array([5.0, 1, 1, 1, 1, 1]), 0, 2.0) == 3
    with pytest.raises(MotorsynergyError, match="longer than 11 steps"):
        distance_window_length(np.ones(11), 10, 1.0)  # m - 1 == t_s: the reference crashed (T = 0)


def test_window_placement_branches():
    assert place_window(1000, 900, 200, 9) == place_window(1000, 900, 200, 9, max_length=1000)
    assert place_window(1000, 900, 200, 9).start == 200  # m == max_length: start kept even if it overflows
    assert (place_window(700, 400, 300, 9).start, place_window(700, 400, 300, 9).length) == (300, 400)
    assert (place_window(699, 400, 300, 9).start, place_window(699, 400, 300, 9).length) == (299, 400)
    assert (place_window(400, 400, 300, 9).start, place_window(400, 400, 300, 9).length) == (0, 400)
    w = place_window(399, 400, 300, 9)
    assert (w.start, w.length, w.n_components) == (0, 399, 9)
    w = place_window(4, 400, 300, 9)
    assert (w.start, w.length, w.n_components) == (0, 4, 4)


def _rollouts(lengths, n_steps, d=6, obs=17, speed=None, seed=0):
    rng = np.random.default_rng(seed)
    n = len(lengths)
    actions = rng.uniform(-1, 1, (n, n_steps, d))
    observations = rng.normal(size=(n, n_steps, obs))
    if speed is not None:
        observations[:, :, 8] = speed
    for e, length in enumerate(lengths):
        actions[e, length:] = np.nan
        observations[e, length:] = np.nan
    return Rollouts(actions=actions, observations=observations, lengths=np.array(lengths), epoch=3)


def test_analyze_checkpoint_distance_rule_and_carry_over():
    hc = analysis_settings("HC")
    full = analyze_checkpoint(_rollouts([1000] * 10, 1000, speed=5.0), hc)
    assert (full.window.start, full.window.length) == (200, 100)  # 100 steps of v = 5 give 500
    short = _rollouts([250] * 10, 250)
    # equal-length files count as m = 1000 (B.2): the distance rule runs, capped by the real 250 steps
    assert analyze_checkpoint(short, hc).window.length == 250 - 1 - 200
    ragged = _rollouts([260, *[280] * 9], 280)
    carried = analyze_checkpoint(ragged, hc, previous_length=77)
    assert (carried.window.start, carried.window.length, carried.common_length) == (260 - 77, 77, 260)
    assert analyze_checkpoint(ragged, hc).window.length == 50  # initial desired_length
    tiny = analyze_checkpoint(_rollouts([6, *[8] * 9], 8), hc, previous_length=77)
    assert (tiny.window.start, tiny.window.length, tiny.window.n_components) == (0, 6, 6)
    assert tiny.spatiotemporal.n_components == 6


def test_ragged_episodes_are_end_aligned():
    ro = _rollouts([700, 650, *[720] * 8], 720, d=4, obs=14)
    res = analyze_checkpoint(ro, analysis_settings("VA4dof"))
    assert (res.common_length, res.window.start, res.window.length) == (650, 250, 400)
    trimmed = end_align(ro.actions, ro.lengths)
    np.testing.assert_array_equal(trimmed[0], ro.actions[0, 50:700])
    manual = np.stack([ro.actions[e, ro.lengths[e] - 650 + 250 : ro.lengths[e] - 650 + 650] for e in range(10)])
    np.testing.assert_allclose(res.spatial.vaf, spatial_synergy(manual).vaf, atol=1e-13)
    np.testing.assert_allclose(
        res.spatiotemporal.vaf, spatiotemporal_synergy(phase_align(manual, 0)).vaf, atol=1e-13
    )


def test_empty_window_and_bad_input():
    va = analysis_settings("VA")
    with pytest.raises(MotorsynergyError, match=r"window .* is empty"):
        analyze_checkpoint(_rollouts([100] * 10, 100, d=2, obs=8), va)  # m = 1000 rule, start 300 > 100 steps
    with pytest.raises(MotorsynergyError, match="expect 6"):
        analyze_checkpoint(_rollouts([100] * 10, 100, d=2, obs=8), analysis_settings("HC"))
    with pytest.raises(MotorsynergyError, match=r"\(n_episodes, n_steps, n_joints\), got shape \(60, 5\)"):
        spatial_synergy(X[0])
    bad = X.copy()
    bad[3, 4, 1] = np.inf
    with pytest.raises(MotorsynergyError, match=r"NaN/inf .*episode 3, step 4, joint 1"):
        spatiotemporal_synergy(bad)
    with pytest.raises(MotorsynergyError, match=r"12 spatiotemporal components .* 10 episodes"):
        spatiotemporal_synergy(X, 12)
    with pytest.raises(MotorsynergyError, match="at least 2 episodes"):
        spatiotemporal_synergy(X[:1])
    with pytest.raises(MotorsynergyError, match="does not fit"):
        analyze_array(X, "spatial", start=50, length=20)
    with pytest.raises(MotorsynergyError, match="unknown R² definition"):
        spatial_synergy(X).r2("squared")


# --- performance indices and the divergence rule (B.8, B.9) ------------------------------------


def test_performance_indices():
    assert performance_indices(10.0, 4.0, 6.0) == {"P": 10.0, "PI": 2.5, "E": 4.0, "PP": 6.0, "PPI": 1.5}
    assert performance_indices(10.0, 4.0, float("nan"))["PP"] == 0.0
    assert performance_indices(10.0, 0.0)["PI"] == float("inf")


def test_divergence_rule_boundaries():
    def flags(p):
        return np.flatnonzero(divergent_checkpoints(np.array(p, dtype=float))).tolist()

    base = [10.0] * 10
    for i, expected in ((5, []), (6, [6]), (8, [8]), (9, [])):  # first six and the last are never removed
        p = list(base)
        p[i] = 30.0
        assert flags(p) == expected, i
    p = list(base)
    p[7] = 10.0 / 0.6  # |P_i - P_{i-1}| / |P_i| = 0.4 exactly: not > 0.4
    assert flags(p) == []
    p[7] = 10.0 / 0.6 + 1e-9
    assert flags(p) == [7]
    p = list(base)
    p[7], p[8] = 30.0, 10.0  # jump on one side only
    p[6] = 30.0
    assert flags(p) == []  # 6 and 7 both 30: neither differs from both neighbours
    assert flags([1, 2]) == [] and flags([]) == []


# --- the settings table -----------------------------------------------------------------------


def test_every_paper_agent_has_settings():
    dims = {
        "HC": 6,
        "HCheavy": 6,
        "HC5dof": 5,
        "HC4dof": 4,
        "HC3doff": 3,
        "HC3dofb": 3,
        "HC2dof": 2,
        "FC": 12,
        "FCheavy": 12,
        "AntRun": 8,
        "AntSquaT": 8,
        "AntSquaTRedundant": 8,
        "HCsquat2dof": 2,
        "HCsquat4dof": 4,
        "HCsquat6dof": 6,
        "VA": 2,
        "VA4dof": 4,
        "VA6dof": 6,
        "VA8dof": 8,
        "RealArm3dof": 3,
        "RealArm4dof": 4,
        "RealArm5dof": 5,
        "RealArm6dof": 6,
        "RealArm7dof": 7,
        "Walker2d": 6,
    }
    for agent, d in dims.items():
        assert AGENTS[agent].n_joints == d, agent
    speed = {"HC": 8, "HC5dof": 7, "HC4dof": 6, "HC3doff": 5, "HC2dof": 4, "FC": 14, "FCheavy": 14, "AntRun": 13}
    for agent, index in speed.items():
        assert AGENTS[agent].x_speed_index == index and AGENTS[agent].window == "distance"
    assert AGENTS["AntRun"].start == 300 and AGENTS["AntRun"].desired_dist == 1000
    assert AGENTS["FCheavy"].checkpoints == (20, 20, 400)
    assert AGENTS["VA6dof"].checkpoints == (30, 30, 390)
    assert (AGENTS["Walker2d"].start, AGENTS["Walker2d"].length) == (200, 240)
    assert analysis_settings("FCheavy_sLGv4").x_speed_index == 14
    assert analysis_settings("HC5dofv3").n_joints == 5 and analysis_settings("VA4dof_bR").length == 400
    assert analysis_settings("RealArm7dofMinE").checkpoints == (3, 3, 90)
    assert analysis_settings("HC", start=150).start == 150


def test_unknown_agent_lists_closest_keys():
    with pytest.raises(MotorsynergyError, match=r"unknown analysis agent 'HalfCheeta'.*closest") as info:
        analysis_settings("HalfCheeta")
    with pytest.raises(MotorsynergyError, match="RealArm"):
        analysis_settings("RealArn7dof")
    assert "fix:" in str(info.value)
    with pytest.raises(MotorsynergyError, match="unknown analysis setting"):
        analysis_settings("HC", windoww=3)
    with pytest.raises(MotorsynergyError, match="fixed window needs length"):
        analysis_settings("HC", window="fixed")


def test_synergy_imports_no_rl_or_simulation_code():
    import subprocess
    import sys

    code = (
        "import sys, motorsynergy.synergy, motorsynergy.synergy.tool\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('jax', 'mujoco', 'gymnasium', 'flax', 'optax')\n"
        "       or m.startswith(('motorsynergy.rl', 'motorsynergy.tasks', 'motorsynergy.bodies',\n"
        "                        'motorsynergy.rollouts'))]\n"
        "assert not bad, bad\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
