"""`motorsynergy synergy FILE`: the tool for any data (.npy/.npz/.csv), its output and its errors."""

from __future__ import annotations

import csv
import pickle
import re

import numpy as np
import pytest

from motorsynergy import MotorsynergyError
from motorsynergy.cli import main
from motorsynergy.rundata import Rollouts, load_rollouts, save_rollouts
from motorsynergy.synergy import analyze_array, spatial_synergy, spatiotemporal_synergy
from motorsynergy.synergy.preprocess import phase_align

RNG = np.random.default_rng(3)
DATA = np.tanh(RNG.normal(size=(6, 80, 4)).cumsum(axis=1) * 0.3)


def _table(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_npy_spatiotemporal_with_window_and_align(tmp_path, capsys):
    path = tmp_path / "emg.npy"
    np.save(path, DATA)
    out = tmp_path / "out.csv"
    args = ["synergy", str(path), "--type", "spatiotemporal", "--window", "10:50", "--align", "1", "-o", str(out),
            "--definition", "reference"]
    assert main(args) == 0
    dec = spatiotemporal_synergy(phase_align(DATA[:, 10:60], 1))
    rows = _table(out)
    assert [r["k"] for r in rows] == ["1", "2", "3", "4", "5"]
    np.testing.assert_allclose([float(r["r2"]) for r in rows], dec.r2("reference"), rtol=1e-12)
    np.testing.assert_allclose([float(r["vaf"]) for r in rows], dec.vaf, rtol=1e-12)
    curve = np.genfromtxt(out, delimiter=",", names=True)  # numbers only: no "area" row
    assert np.isfinite(curve["r2"]).all() and curve["k"].tolist() == [1, 2, 3, 4, 5]
    (area,) = _table(tmp_path / "out.area.csv")
    assert float(area["r2"]) == pytest.approx(dec.area("reference"), rel=1e-12)
    assert float(area["vaf"]) == pytest.approx(dec.area("vaf"), rel=1e-12)
    printed = capsys.readouterr().out
    assert "area = " in printed and "k=5" in printed


def test_csv_with_header_time_and_episode_columns(tmp_path):
    path = tmp_path / "mocap.csv"
    lines = ["time,episode,hip,knee,ankle"]
    for e in range(3):
        for t in range(40 + e):  # unequal episodes: end-aligned to the shortest
            lines.append(f"{t * 0.01},{e},{np.sin(t / 5 + e)},{np.cos(t / 3)},{0.1 * t}")
    path.write_text("\n".join(lines) + "\n")
    assert main(["synergy", str(path), "--type", "spatial", "--definition", "vaf"]) == 0
    rows = _table(tmp_path / "mocap.spatial.pca.synergy.csv")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    episodes = [data[data[:, 1] == e][-40:, 2:] for e in range(3)]
    np.testing.assert_allclose(
        [float(r["r2"]) for r in rows], spatial_synergy(np.stack(episodes)).vaf, rtol=1e-12
    )


def test_npz_rollout_file(tmp_path):
    lengths = np.array([80, 70, 80, 80, 75, 80])
    actions = DATA.copy()
    for e, n in enumerate(lengths):
        actions[e, n:] = np.nan
    path = save_rollouts(
        tmp_path / "000010.npz",
        Rollouts(actions=actions, observations=np.zeros((6, 80, 1)), lengths=lengths, epoch=10),
    )
    assert main(["synergy", str(path), "--type", "spatial", "-o", str(tmp_path / "o.csv")]) == 0
    expected = analyze_array(np.stack([actions[e, n - 70 : n] for e, n in enumerate(lengths)]), "spatial")
    np.testing.assert_allclose([float(r["r2"]) for r in _table(tmp_path / "o.csv")], expected.vaf, rtol=1e-12)


@pytest.mark.parametrize(
    ("name", "writer", "args", "message"),
    [
        ("text.npy", lambda p: p.write_text("hello"), [], "not a .npy file"),
        (
            "obj.npy",
            lambda p: np.save(p, np.array([{"a": 1}], dtype=object), allow_pickle=True),
            [],
            "pickled object array",
        ),
        ("rank4.npy", lambda p: np.save(p, np.zeros((2, 3, 4, 5))), [], "got shape \\(2, 3, 4, 5\\)"),
        ("nan.npy", lambda p: np.save(p, np.where(DATA > 0.9, np.nan, DATA)), [], "NaN/inf"),
        ("ok.npy", lambda p: np.save(p, DATA), ["--window", "70:20"], "does not fit in 80 steps"),
        ("one.npy", lambda p: np.save(p, DATA[0]), [], "at least 2 episodes"),
        ("zip.npz", lambda p: p.write_bytes(b"PK nope"), [], "not a .npz file"),
        ("words.csv", lambda p: p.write_text("a,b\n1,x\n"), [], "line 2 is not numeric"),
        ("pickle.npy", lambda p: p.write_bytes(pickle.dumps({"a": 1})), [], "not a .npy file"),
        ("data.txt", lambda p: p.write_text("1 2"), [], "unsupported file type"),
    ],
)
def test_bad_files_exit_2_with_file_problem_fix(tmp_path, capsys, name, writer, args, message):
    path = tmp_path / name
    writer(path)
    assert main(["synergy", str(path), "--type", "spatiotemporal", *args]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "fix:" in err
    assert re.search(message, err), err
    assert not list(tmp_path.glob("*.synergy.csv"))  # nothing written


def _native_run(tmp_path, p_values, with_stats=True):
    """A run folder as the rollouts layer writes it: run.json + rollouts/<epoch>.npz with stats."""
    from motorsynergy.fileio import atomic_write_json
    from motorsynergy.rundata import rollout_path, run_dir

    run = run_dir(tmp_path, "exp", "VA-Energy0-v0", "sac", 0)
    atomic_write_json(
        run / "run.json",
        {
            "env_id": "VA-Energy0-v0",
            "env_kwargs": {},
            "algo": "sac",
            "seed": 0,
            "analysis_agent": "VA",
            "status": "complete",
        },
    )
    rng = np.random.default_rng(0)
    for epoch, p in enumerate(p_values, start=1):
        stats = (
            {
                "ori_return_mean": p,
                "ori_return_std": 1.0,
                "energy_mean": 2.0,
                "energy_std": 0.1,
                "pure_return_mean": p / 2,
                "pure_return_std": 0.0,
            }
            if with_stats
            else {}
        )
        ro = Rollouts(
            actions=rng.uniform(-1, 1, (10, 30, 2)),
            observations=rng.normal(size=(10, 30, 8)),
            lengths=np.full(10, 30),
            epoch=epoch,
            stats=stats,
        )
        save_rollouts(rollout_path(run, epoch), ro)
    return run


def test_analyze_run_divergence_removal_and_overrides(tmp_path):
    from motorsynergy.synergy import analyze_run

    p = [10.0, 11, 12, 13, 14, 15, 16, 60, 18, 19]  # index 7 jumps > 40 % from both neighbours
    run = _native_run(tmp_path, p)
    with pytest.raises(MotorsynergyError, match="is empty"):  # VA's window [300, 700) does not fit 30 steps
        analyze_run(run)
    assert not (run / "synergy.csv").exists()
    path = analyze_run(run, overrides={"start": 5, "length": 20})
    rows = _table(path)
    assert [r["Checkpoint"] for r in rows] == [f"C{c}" for c in range(10, 0, -1)]
    assert float(rows[0]["PP"]) == 9.5 and float(rows[0]["PPI"]) == 4.75 and float(rows[0]["PI"]) == 9.5
    assert main(["analyze", str(run), "--no-div", "--start", "5", "--length", "20"]) == 0
    kept = [r["Checkpoint"] for r in _table(run / "synergy_no_div.csv")]
    assert kept == [f"C{c}" for c in (10, 9, 7, 6, 5, 4, 3, 2, 1)]  # C8 (index 7) removed
    # the spatial area equals an independent computation on the window
    ro = load_rollouts(run / "rollouts" / "000010.npz")
    assert float(rows[0]["Spatial area"]) == pytest.approx(spatial_synergy(ro.actions[:, 5:25]).area(), rel=1e-12)


def test_analyze_run_without_stats_names_file(tmp_path, capsys):
    run = _native_run(tmp_path, [1.0, 2.0], with_stats=False)
    assert main(["analyze", str(run), "--start", "0", "--length", "10"]) == 2
    err = capsys.readouterr().err
    assert "000002.npz" in err and "stats/ori_return_mean" in err and "fix:" in err
    assert not (run / "synergy.csv").exists()
