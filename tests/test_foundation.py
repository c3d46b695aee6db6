"""The package foundation: CLI entry point, atomic files, pickle-free loading."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from motorsynergy import MotorsynergyError, __version__
from motorsynergy.cli import main
from motorsynergy.fileio import atomic_directory, atomic_write_json, load_npz, read_json, save_npz


def test_cli_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert __version__ in capsys.readouterr().out


def test_cli_runs_as_module():
    out = subprocess.run([sys.executable, "-m", "motorsynergy", "--help"], capture_output=True, text=True)
    assert out.returncode == 0
    assert "motorsynergy" in out.stdout


def test_error_message_names_where_and_fix():
    err = MotorsynergyError("bad shape", where="a.npy", fix="add an axis")
    assert str(err) == "a.npy: bad shape — fix: add an axis"


def test_npz_round_trip_and_required_keys(tmp_path):
    path = tmp_path / "x.npz"
    save_npz(path, {"a": np.arange(3.0)})
    np.testing.assert_array_equal(load_npz(path, required=("a",))["a"], np.arange(3.0))
    with pytest.raises(MotorsynergyError, match="missing arrays"):
        load_npz(path, required=("b",))


def test_npz_refuses_object_arrays(tmp_path):
    with pytest.raises(MotorsynergyError, match="pickle"):
        save_npz(tmp_path / "x.npz", {"a": np.array([1, "x"], dtype=object)})
    np.savez(tmp_path / "obj.npz", a=np.array([{"k": 1}], dtype=object))  # pickles the dict
    with pytest.raises(MotorsynergyError, match="pickled objects"):
        load_npz(tmp_path / "obj.npz")


def test_truncated_npz_is_reported(tmp_path):
    path = tmp_path / "x.npz"
    save_npz(path, {"a": np.arange(1000.0)})
    path.write_bytes(path.read_bytes()[:50])
    with pytest.raises(MotorsynergyError, match="truncated or corrupt"):
        load_npz(path)


def test_json_round_trip_and_corrupt(tmp_path):
    path = tmp_path / "r.json"
    atomic_write_json(path, {"x": np.float64(1.5), "a": np.arange(2)})
    assert read_json(path) == {"x": 1.5, "a": [0, 1]}
    path.write_text("{not json")
    with pytest.raises(MotorsynergyError, match="not valid JSON"):
        read_json(path)


def test_atomic_directory_leaves_nothing_on_error(tmp_path):
    target = tmp_path / "ckpt"
    with pytest.raises(RuntimeError), atomic_directory(target) as tmp:
        (tmp / "half").write_text("x")
        raise RuntimeError("crash")
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []
    with atomic_directory(target) as tmp:
        (tmp / "full").write_text("y")
    assert (target / "full").read_text() == "y"


def test_closest_names_hints_only_names_with_a_near_match():
    from motorsynergy.errors import closest_names

    options = ["energy_weight", "mass_scale", "joints"]
    assert closest_names(["energy_weigth", "nonsense"], options) == " (closest: energy_weigth → energy_weight)"
    assert closest_names(["nonsense"], options) == ""  # no empty hint lists in a message


def test_require_names_lists_what_is_missing_and_what_is_there():
    from motorsynergy.errors import require_names

    require_names(["a"], ["a", "b"], kind="columns", where="t.csv", fix="x")
    with pytest.raises(MotorsynergyError, match=r"t.csv: missing columns \['c'\]; found \['a', 'b'\] — fix: x"):
        require_names(["a", "c"], ["a", "b"], kind="columns", where="t.csv", fix="x")
