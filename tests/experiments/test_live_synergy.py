"""Training in synergy space with live synergy: one tiny run checks both end to end.

* ``train --synergy-space FILE.npz --k 2``: the run's env acts through W (env_kwargs in run.json), rollouts
  record the 2 activations and the 6 joint actions the wrapper made of them;
* ``--live-synergy``: each checkpoint's rows equal a separate ``collect`` + ``analyze`` bit for bit, and
  ``collect`` reuses the live rollouts.
"""

from __future__ import annotations

import csv
import json
import shutil

import numpy as np

from motorsynergy.cli import main
from motorsynergy.fileio import load_npz


def _rows(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_synergy_space_training_with_live_synergy(tmp_path, capsys):
    from motorsynergy.tasks.synergy_space import SynergyActionWrapper

    rng = np.random.default_rng(0)
    recording = np.tanh(rng.standard_normal((10, 200, 2)) @ rng.standard_normal((2, 6)) * 0.4)
    np.save(tmp_path / "gait.npy", recording)
    basis = tmp_path / "gait.npz"
    assert main(["synergy", str(tmp_path / "gait.npy"), "--type", "spatial", "--save-synergies", str(basis),
                 "--k", "2"]) == 0
    results = tmp_path / "results"
    args = ["train", "--env", "HalfCheetah-Energy0-v0", "--epochs", "2", "--epoch-length", "50", "--warmup-steps",
            "50", "--hidden", "8", "8", "--eval-episodes", "1", "--checkpoint-every", "1", "--results",
            str(results), "--experiment", "live", "--no-progress", "--synergy-space", str(basis), "--k", "2",
            "--live-synergy", "--live-episodes", "10", "--live-steps", "250"]
    assert main(args) == 0
    assert "live synergy:" in capsys.readouterr().out
    run = results / "live" / "HalfCheetah-Energy0-v0" / "sac" / "seed-1"
    kwargs = json.loads((run / "run.json").read_text())["env_kwargs"]
    assert np.array(kwargs["synergies"]).shape == (2, 6)
    saved = load_npz(basis)
    np.testing.assert_allclose(kwargs["synergies"], saved["W"])
    np.testing.assert_allclose(kwargs["synergy_mean"], saved["mean"])

    live = _rows(run / "synergy_live.csv")
    assert [r["epoch"] for r in live] == ["1", "2"]
    ro = load_npz(run / "rollouts" / "000002.npz")
    assert ro["actions"].shape == (10, 250, 2) and ro["applied_actions"].shape == (10, 250, 6)
    wrapper = SynergyActionWrapper.__new__(SynergyActionWrapper)  # the mapping alone, no env
    wrapper.mean, wrapper.scale = np.asarray(kwargs["synergy_mean"]), np.asarray(kwargs["synergy_scale"])
    basis_rows = wrapper.scale[:, None] * np.asarray(kwargs["synergies"])
    expected = np.clip(wrapper.mean + np.clip(ro["actions"], -1, 1) @ basis_rows, -1, 1)
    np.testing.assert_allclose(ro["applied_actions"], expected, atol=1e-6)  # float32 actions

    # a separate collect + analyze of the same checkpoints, in a copy of the run without its rollouts
    copy = tmp_path / "copy" / "live" / "HalfCheetah-Energy0-v0" / "sac" / "seed-1"
    shutil.copytree(run, copy, ignore=shutil.ignore_patterns("rollouts", "synergy_live.csv", "manifest*", ".*"))
    assert main(["collect", str(copy), "--episodes", "10", "--steps", "250", "--all-checkpoints"]) == 0
    for epoch in (1, 2):
        a = load_npz(run / "rollouts" / f"{epoch:06d}.npz")
        b = load_npz(copy / "rollouts" / f"{epoch:06d}.npz")
        assert sorted(a) == sorted(b)
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert main(["analyze", str(copy)]) == 0
    separate = {r["Checkpoint"]: r for r in _rows(copy / "synergy.csv")}
    for row in live:
        other = separate[row["Checkpoint"]]
        assert {k: row[k] for k in other} == other  # the same strings: the same float64 values

    # the collect stage reuses the live rollouts instead of recomputing them
    capsys.readouterr()
    assert main(["collect", str(run), "--episodes", "10", "--steps", "250", "--all-checkpoints"]) == 0
    assert "2 already done" in capsys.readouterr().out
