"""`motorsynergy synergy FILE`: the tool for any data (.npy/.npz/.csv), its output and its errors."""

from __future__ import annotations

import csv
import pickle

import numpy as np
import pytest

from motorsynergy.cli import main
from motorsynergy.rundata import Rollouts, save_rollouts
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
    args = ["synergy", str(path), "--type", "spatiotemporal", "--window", "10:50", "--align", "1", "-o", str(out)]
    assert main(args) == 0
    dec = spatiotemporal_synergy(phase_align(DATA[:, 10:60], 1))
    rows = _table(out)
    assert [r["k"] for r in rows] == ["1", "2", "3", "4", "5", "area"]
    np.testing.assert_allclose([float(r["r2"]) for r in rows[:-1]], dec.r2("reference"), rtol=1e-12)
    np.testing.assert_allclose([float(r["vaf"]) for r in rows[:-1]], dec.vaf, rtol=1e-12)
    assert float(rows[-1]["r2"]) == pytest.approx(dec.area("reference"), rel=1e-12)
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
    rows = _table(tmp_path / "mocap.spatial.synergy.csv")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    episodes = [data[data[:, 1] == e][-40:, 2:] for e in range(3)]
    np.testing.assert_allclose(
        [float(r["r2"]) for r in rows[:-1]], spatial_synergy(np.stack(episodes)).vaf, rtol=1e-12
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
    np.testing.assert_allclose([float(r["r2"]) for r in _table(tmp_path / "o.csv")[:-1]], expected.vaf, rtol=1e-12)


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
    assert __import__("re").search(message, err), err
    assert not list(tmp_path.glob("*.synergy.csv"))  # nothing written
