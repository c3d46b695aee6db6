"""Legacy round trip: reference layout -> import -> analyze -> summarize, checked against an independent
loop-for-loop implementation of the reference formulas (spec A.3, B, C) written here; plus the restricted
unpickler and bad input."""

from __future__ import annotations

import collections
import csv
import json
import os
import pickle
from pathlib import Path

import numpy as np
import pytest

from legacy_helpers import (
    DATASET,
    N_EPISODES,
    _ragged_object,
    write_reference_checkpoint,
    write_reference_dataset,
)
from motorsynergy import MotorsynergyError
from motorsynergy.cli import main
from motorsynergy.fileio import read_json
from motorsynergy.rundata import load_rollouts
from motorsynergy.synergy import analyze_experiment, import_legacy, summarize_experiment
from motorsynergy.synergy.legacy import parse_legacy_name
from motorsynergy.synergy.safe_npy import read_npy

# ---------------------------------------------------------------------------------------------
# An independent, loop-for-loop implementation of the reference formulas (spec B.2-B.10)
# ---------------------------------------------------------------------------------------------


def simps_avg(y):
    """scipy 1.4.1 simps(y, x=1..n, even='avg'), written out for unit spacing."""
    n = len(y)

    def simpson_odd(vals):  # composite Simpson on an odd number of points
        total = 0.0
        for i in range(0, len(vals) - 2, 2):
            total += (vals[i] + 4 * vals[i + 1] + vals[i + 2]) / 3.0
        return total

    if n == 1:
        return 0.0
    if n == 2:
        return (y[0] + y[1]) / 2.0
    if n % 2 == 1:
        return simpson_odd(y)
    first = simpson_odd(y[: n - 1]) + (y[n - 2] + y[n - 1]) / 2.0
    last = (y[0] + y[1]) / 2.0 + simpson_odd(y[1:])
    return (first + last) / 2.0


def reference_rows(names_desc, data, agent, initial_length=50):
    rows = []
    desired_length = initial_length  # the reference's global window length
    for name in names_desc:
        acts, states, dicts = data[name]
        lengths = [len(a) for a in acts]
        if len(set(lengths)) > 1:
            m = min(lengths)
            X = [np.array(a[len(a) - m :]) for a in acts]
            S = [np.array(s[len(s) - m :]) for s in states]
        else:
            m = 1000
            X, S = [np.array(a) for a in acts], [np.array(s) for s in states]
        X, S = X[:N_EPISODES], S[:N_EPISODES]
        ts, k_st = agent["start"], 9
        if agent["speed"] is not None:
            if m == 1000 or m > 300:
                v = S[0][:, agent["speed"]]
                found = None
                total = 0.0
                for ell in range(1, m - 1 - ts + 1):
                    total += v[ts + ell - 1]
                    if total >= agent["dist"]:
                        found = ell
                        break
                desired_length = found if found is not None else m - 1 - ts
        else:
            desired_length = agent["fixed"]
        T = desired_length
        if m == 1000 or m >= ts + T:
            a = ts
        elif m >= T:
            a = m - T
        else:
            a, T, k_st = 0, m, min(9, m)
        desired_length = T
        windows = [x[a : a + T] for x in X]
        D = windows[0].shape[1]
        # B.4 roll + B.5 spatiotemporal
        M = np.zeros((len(windows), D * T))
        for l, w in enumerate(windows):
            tau = int(np.argmax(w[:, 0]))
            rolled = np.roll(w, -tau, axis=0)
            for d in range(D):
                mean = sum(rolled[t, d] for t in range(T)) / T
                for t in range(T):
                    M[l, d * T + t] = rolled[t, d] - mean
        _, _, vt = np.linalg.svd(M, full_matrices=False)
        s = M.mean(axis=0) @ np.ones(D * T)  # the scalar "mean" of the reference SST
        r2_st = []
        for k in range(1, k_st + 1):
            Vk = vt[:k].T
            r2_st.append(1 - np.linalg.norm(M - M @ Vk @ Vk.T) / np.linalg.norm(M - s))
        # B.6 spatial on the rolled data, PCA refitted per k
        P = np.concatenate([np.roll(w, -int(np.argmax(w[:, 0])), axis=0) for w in windows])
        P = P - P.mean(axis=0)
        _, _, pvt = np.linalg.svd(P, full_matrices=False)
        r2_sp = []
        for k in range(1, D + 1):
            Wk = pvt[:k].T
            r2_sp.append(1 - np.sum((P - P @ Wk @ Wk.T) ** 2) / np.sum((P - P.mean(axis=0)) ** 2))
        p = float(dicts["reward"]["ori-return-average"])
        e = float(dicts["reward"]["total-energy-average"])
        pp = float(dicts["pure"]["pure-return-average"]) if "pure" in dicts else 0.0
        rows.append(
            {
                "Checkpoint": "C" + name.split("_C")[1].split("_")[0],
                "Surface Area": simps_avg(r2_st),
                "P": p,
                "PI": p / e,
                "E": e,
                "PP": pp,
                "PPI": pp / e if "pure" in dicts else 0.0,
                "Spatial area": simps_avg(r2_sp),
            }
        )
    return rows


def _read(path):
    with open(path, newline="") as handle:
        reader = csv.reader(handle)
        return next(reader), list(reader)


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("legacy")
    root, data = write_reference_dataset(tmp)
    runs = import_legacy(root.parent.parent, tmp / "results", "legacy")  # found below experiments_results
    return tmp, root, data, runs


def test_import_writes_run_folders(imported):
    tmp, _, data, runs = imported
    exp = tmp / "results" / "legacy"
    assert sorted(p.relative_to(exp).as_posix() for p in runs) == [
        "HalfCheetah-Energy0-v0/sac/seed-r1",
        "HalfCheetah-Energy0-v0/td3/seed-v3r1",
        "VA-Energy0-v0/sac/seed-r2",
    ]
    meta = read_json(exp / "HalfCheetah-Energy0-v0/td3/seed-v3r1/run.json")
    assert (meta["status"], meta["analysis_agent"], meta["seed"], meta["algo"]) == (
        "imported",
        "HC",
        "v3r1",
        "td3",
    )
    assert meta["legacy_name"] == "HC_E0_TD3_v3r1"
    ro = load_rollouts(exp / "HalfCheetah-Energy0-v0/sac/seed-r1/rollouts/000200.npz")
    acts, states, dicts = data["HC_E0_C200_r1"]
    assert ro.lengths.tolist() == [5, *[900] * 9]
    np.testing.assert_array_equal(ro.actions[1, :900], acts[1])
    np.testing.assert_array_equal(ro.observations[0, :5], states[0])
    assert np.isnan(ro.actions[0, 5:]).all()
    assert ro.stats["ori_return_mean"] == float(dicts["reward"]["ori-return-average"])
    assert ro.stats["pure_return_std"] == dicts["pure"]["pure-return-std"]
    td3 = load_rollouts(exp / "HalfCheetah-Energy0-v0/td3/seed-v3r1/rollouts/000100.npz")
    assert np.isnan(td3.stats["pure_return_mean"])  # no pure dict


def test_analyze_matches_loop_implementation(imported):
    tmp, _, data, _ = imported
    exp = tmp / "results" / "legacy"
    paths = analyze_experiment(exp)
    assert len(paths) == 3
    for base, trial, agent, checkpoints, _ in DATASET:
        names = [f"{base}_C{c}_{trial}" for c in sorted(checkpoints, reverse=True)]
        expected = reference_rows(names, data, agent)
        env = parse_legacy_name(names[0])
        header, rows = _read(exp / env.env_id / env.algo / f"seed-{trial}" / "synergy.csv")
        assert header == ["Checkpoint", "Surface Area", "P", "PI", "E", "PP", "PPI", "Spatial area"]
        assert [r[0] for r in rows] == [e["Checkpoint"] for e in expected]  # final -> first
        for row, exp_row in zip(rows, expected, strict=True):
            got = np.array([float(v) for v in row[1:]])
            want = np.array([exp_row[h] for h in header[1:]])
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)


def test_carried_window_length_is_reproduced(imported):
    tmp, _, _, _ = imported
    run = tmp / "results/legacy/HalfCheetah-Energy0-v0/sac/seed-r1"
    analyze_experiment(tmp / "results/legacy")
    with open(run / "synergy_long.csv") as handle:
        rows = [r for r in csv.DictReader(handle) if r["metric"] in ("window/start", "window/length")]
    win = {(r["checkpoint"], r["metric"]): float(r["value"]) for r in rows}
    # C400 (m = 250 <= 300) keeps C500's distance length; C200 (m = 5) uses the whole episode, K = 5
    assert win[("C400", "window/length")] == win[("C500", "window/length")]
    assert win[("C400", "window/start")] == 250 - win[("C500", "window/length")]
    assert (win[("C200", "window/start")], win[("C200", "window/length")]) == (0, 5)


def test_no_div_and_summaries(imported):
    tmp, _, _, _ = imported
    exp = tmp / "results" / "legacy"
    analyze_experiment(exp, no_div=True)  # too few checkpoints: the rule keeps every one (i >= 6)
    _, rows = _read(exp / "HalfCheetah-Energy0-v0/sac/seed-r1/synergy_no_div.csv")
    assert len(rows) == 5
    analyze_experiment(exp)
    summary = summarize_experiment(exp)
    header, rows = _read(exp / "summary" / "HalfCheetah-Energy0-v0" / "process_all_surface.csv")
    assert header[:4] == ["Trials", "Corr SA_P", "Corr SA_PI", "Corr SA_E"]
    assert [r[0] for r in rows] == ["HC_E0_r1", "HC_E0_TD3_v3r1"]  # SAC first, then TD3
    _, synergy = _read(exp / "HalfCheetah-Energy0-v0/sac/seed-r1/synergy.csv")
    sa = [float(r[1]) for r in synergy][::-1]  # training order
    p = [float(r[2]) for r in synergy][::-1]
    run_row = dict(zip(header, rows[0], strict=True))
    assert float(run_row["FSA"]) == pytest.approx(sa[-1], rel=1e-12)
    assert float(run_row["DSA"]) == pytest.approx(sa[-1] - sa[0], rel=1e-12)
    assert float(run_row["ASA"]) == pytest.approx(max(sa) - min(sa), rel=1e-12)
    assert float(run_row["Corr SA_P"]) == pytest.approx(np.corrcoef(sa, p)[0, 1], rel=1e-12)
    assert rows[1][header.index("Corr SA_PP")] == "nan"  # PP = 0 everywhere: constant
    header, rows = _read(exp / "summary" / "VA-Energy0-v0" / "final_summary.csv")
    assert [r[0] for r in rows] == ["SAC", "TD3"] and rows[1][1] == "nan"
    assert header[4] == "corr_SA_PI std"
    assert summary.name == "summary.csv" and (exp / "summary_long.csv").is_file()


# ---------------------------------------------------------------------------------------------
# The restricted unpickler and bad input
# ---------------------------------------------------------------------------------------------


class _Evil:
    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _write_object_npy(path: Path, obj) -> None:
    with path.open("wb") as fh:
        np.lib.format.write_array_header_1_0(fh, {"descr": "|O", "fortran_order": False, "shape": ()})
        pickle.dump(obj, fh, protocol=3)


def test_pickle_calling_os_system_is_refused_without_running(tmp_path):
    marker = tmp_path / "pwned"
    path = tmp_path / "HC_E0_C100_r1.npy"
    _write_object_npy(path, collections.OrderedDict(x=_Evil(marker)))
    with pytest.raises(MotorsynergyError, match=r"HC_E0_C100_r1\.npy.*(posix|os)\.system.*not plain data"):
        read_npy(path, allow_objects=True)
    assert not marker.exists()


def test_other_non_plain_pickles_are_refused(tmp_path):
    path = tmp_path / "x.npy"
    _write_object_npy(path, collections.Counter(a=1))
    with pytest.raises(MotorsynergyError, match="Counter"):
        read_npy(path, allow_objects=True)
    np.save(tmp_path / "ok.npy", collections.OrderedDict(a=np.float64(1.5), b=[np.arange(3)]), allow_pickle=True)
    value = read_npy(tmp_path / "ok.npy", allow_objects=True).item()
    assert value["a"] == 1.5 and value["b"][0].tolist() == [0, 1, 2]
    with pytest.raises(MotorsynergyError, match="pickled object array"):
        read_npy(tmp_path / "ok.npy")  # not allowed where a plain array is expected


def test_import_of_bad_data_writes_nothing(tmp_path):
    root, _ = write_reference_dataset(tmp_path)
    marker = tmp_path / "pwned"
    _write_object_npy(root / "reward_energy_dict" / "VA_E0_C3_r2.npy", collections.OrderedDict(x=_Evil(marker)))
    with pytest.raises(MotorsynergyError, match=r"VA_E0_C3_r2\.npy"):
        import_legacy(root, tmp_path / "results")
    assert not marker.exists() and not (tmp_path / "results").exists()  # HC runs were not written either


@pytest.mark.parametrize(
    ("where", "content", "message"),
    [
        ("actions_npy", b"not numpy at all", "not a .npy file"),
        ("actions_npy", "dict", "expected actions"),
        ("reward_energy_dict", "array", "expected a dictionary"),
        ("actions_npy", "nan", "NaN"),
        ("actions_npy", "rank2", r"must be \(n_episodes, n_steps, size\)"),
    ],
)
def test_bad_files_name_file_problem_and_fix(tmp_path, where, content, message):
    root = tmp_path / "trajectory_npy"
    for sub in ("actions_npy", "states_npy", "reward_energy_dict", "pure_reward_dict"):
        (root / sub).mkdir(parents=True)
    write_reference_checkpoint(root, "VA_E0_C1_r1", [20] * 10, 2, 8, None, np.random.default_rng(0))
    path = root / where / "VA_E0_C1_r1.npy"
    if content == "dict":
        np.save(path, {"a": 1.0}, allow_pickle=True)
    elif content == "array":
        np.save(path, np.zeros(3))
    elif content == "nan":
        arr = np.load(path)
        arr[2, 3, 1] = np.nan
        np.save(path, arr)
    elif content == "rank2":
        np.save(path, np.zeros((20, 2)))
    else:
        path.write_bytes(content)
    with pytest.raises(MotorsynergyError, match=message) as info:
        import_legacy(root, tmp_path / "results")
    assert str(path) in str(info.value) and " — fix: " in str(info.value)
    assert not (tmp_path / "results").exists()


def test_bad_names_and_unknown_tags(tmp_path):
    with pytest.raises(MotorsynergyError, match="does not follow"):
        parse_legacy_name("HC_C100")
    with pytest.raises(MotorsynergyError, match="unknown energy tag 'Q9'"):
        parse_legacy_name("HC_Q9_C100_r1")
    cases = {
        "HCheavy_E0_C100_r1": "HalfCheetahHeavy-Energy0-v0",
        "HCsquat4dof_Ealt_C120_r1": "HalfCheetahSquat4dof-EnergyAlt-v0",
        "HC3doff_E1_C100_r1": "HalfCheetah3doff-EnergyOne-v0",
        "HC_E0_TD3v9_C100_r1": "HalfCheetah-Energy0-v9",
        "FC_sLT_C100_r1": "FullCheetah-SymlossT-v0",
        "RealArm7dof_E0v5_C90_r1": "RealArm7dof-Energy0-v5",
        "VA6dof_E0_C390_r5": "VA6dof-Energy0-v0",
        "FCheavy_minSG_C20_r1": "FullCheetahHeavy-MinSpringG-v0",
        "AntRun_Ep5_C15_r3": "AntRun-EnergyPoint5-v0",
    }
    for name, env_id in cases.items():
        assert parse_legacy_name(name).env_id == env_id


def test_cli_import_analyze_summarize(tmp_path, capsys):
    root = tmp_path / "trajectory_npy"
    for sub in ("actions_npy", "states_npy", "reward_energy_dict", "pure_reward_dict"):
        (root / sub).mkdir(parents=True)
    rng = np.random.default_rng(1)
    for c in (1, 2, 3):
        write_reference_checkpoint(root, f"VA_E0_C{c}_r1", [1000] * 10, 2, 8, None, rng)
    assert main(["import-legacy", str(root), "--out", str(tmp_path / "res"), "--experiment", "old"]) == 0
    exp = tmp_path / "res" / "old"
    assert main(["analyze", str(exp), "--start", "100", "--length", "50"]) == 0
    assert main(["summarize", str(exp)]) == 0
    _, rows = _read(exp / "VA-Energy0-v0/sac/seed-r1/synergy.csv")
    assert [r[0] for r in rows] == ["C3", "C2", "C1"]
    assert main(["summarize", str(tmp_path / "nowhere")]) == 2
    assert "folder not found" in capsys.readouterr().err


def test_numpy1_protocol3_pickles_are_read(tmp_path):
    """Files written by numpy 1.18 name ``numpy.core.multiarray`` (numpy 2 writes ``numpy._core``)."""
    reward = collections.OrderedDict([("ori-return-average", np.float64(12.5)), ("total-energy-std", 3.0)])
    ragged = _ragged_object([np.ones((3, 2)), np.zeros((2, 2))])
    for name, value in (("dict", np.array(reward, dtype=object)), ("ragged", ragged)):
        payload = pickle.dumps(value, protocol=3).replace(b"numpy._core.multiarray\n", b"numpy.core.multiarray\n")
        assert b"numpy.core.multiarray\n_reconstruct" in payload
        path = tmp_path / f"{name}.npy"
        with path.open("wb") as fh:
            np.lib.format.write_array_header_1_0(fh, {"descr": "|O", "fortran_order": False, "shape": value.shape})
            fh.write(payload)
        got = read_npy(path, allow_objects=True)
        if name == "dict":
            assert got.item() == reward and isinstance(got.item()["ori-return-average"], np.float64)
        else:
            assert [np.asarray(e).shape for e in got] == [(3, 2), (2, 2)]


def test_force_reimport_removes_only_what_an_import_wrote(tmp_path):
    root, _ = write_reference_dataset(tmp_path)
    runs = import_legacy(root, tmp_path / "results")
    run = runs[0]
    (run / "my-notes.txt").write_text("the user's own file")
    before = sorted(p.name for p in (run / "rollouts").iterdir())
    with pytest.raises(MotorsynergyError, match="already exist"):
        import_legacy(root, tmp_path / "results")
    again = import_legacy(root, tmp_path / "results", force=True)
    assert again == runs
    assert (run / "my-notes.txt").read_text() == "the user's own file"  # --force used to delete it
    assert sorted(p.name for p in (run / "rollouts").iterdir()) == before
    assert read_json(run / "run.json")["status"] == "imported"


def test_force_refuses_a_folder_the_import_did_not_write(tmp_path):
    root, _ = write_reference_dataset(tmp_path)
    run = import_legacy(root, tmp_path / "results")[0]
    record = read_json(run / "run.json")
    (run / "run.json").write_text(json.dumps({**record, "status": "complete"}))  # a trained run now
    with pytest.raises(MotorsynergyError, match="not written by import-legacy"):
        import_legacy(root, tmp_path / "results", force=True)
    assert read_json(run / "run.json")["status"] == "complete"
