"""The README's main job at smoke size: `motorsynergy demo` on the real 4-joint arm, 1 seed, 2 epochs."""

from __future__ import annotations

import csv

import pytest

pytest.importorskip("motorsynergy.rl", reason="the rl layer (issue 4) is not merged yet")

from motorsynergy.cli import main
from motorsynergy.experiments.demo import demo_config
from motorsynergy.rundata import load_rollouts, rollout_path


def test_demo_command_runs_end_to_end_on_the_arm(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--seeds", "1", "--epochs", "2"]) == 0
    printed = capsys.readouterr().out
    assert "[train] VA4dof-Energy0-v0/sac/seed-1  epoch 2 (2/2)" in printed
    assert "[demo] mean over seeds           2" in printed and "[demo] files" in printed
    (run,) = demo_config(out, seeds=(1,), epochs=2).run_dirs()
    rollouts = load_rollouts(rollout_path(run, 2))
    assert rollouts.actions.shape == (10, 1000, 4)  # VA4dof: four joints, reference 10 x 1000 rollouts
    with open(run / "synergy.csv", newline="") as handle:
        (row,) = list(csv.DictReader(handle))
    assert row["Checkpoint"] == "C2"
    assert 0.0 <= float(row["Spatial area"]) <= 3.0  # 4 components: area over k = 1..4 lies in [0, 3]
    assert (out / "summary.csv").is_file()
    # a second call redoes nothing and prints the same table
    assert main(["demo", "--out", str(out), "--seeds", "1", "--epochs", "2"]) == 0
    again = capsys.readouterr().out
    assert "[collect] VA4dof-Energy0-v0/sac/seed-1  checkpoint 2 (1/1)  already done" in again
