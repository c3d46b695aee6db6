"""Pinned numbers: a seed-1 training curve and one checkpoint's synergy row, frozen before the restructuring.

Issue 11 restructures the learner loop and the task families without changing a number. This test runs a tiny
experiment end to end (SAC, 8x8 networks, seed 1, 2 epochs of 300 steps on HalfCheetah-Energy0-v0, 5 rollouts of
100 steps per checkpoint, a fixed 40-step analysis window, 4 spatiotemporal components) and compares the
progress.csv curve and the synergy.csv row of the final checkpoint with the values that the code at commit d9f055c
(before any restructuring) produced for the same configuration: they were obtained by running this module as a
script (``python tests/experiments/test_pinned_numbers.py`` prints them) on that commit and copying the output
here; two runs, with and without the Makefile's XLA flags, gave identical digits. The relative tolerance of 1e-9
allows only for the printed precision; a restructuring that changes a summation order or a random stream fails it.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from motorsynergy.experiments import PipelineConfig, Progress, run_pipeline
from motorsynergy.rl import SACConfig, TrainConfig
from motorsynergy.rollouts import CollectConfig

#: progress.csv of seed 1 at commit d9f055c: column -> value after each epoch.
PINNED_CURVE: dict[str, tuple[float, ...]] = {
    "env_steps": (400.0, 700.0),
    "train/episodes": (1.0, 1.0),
    "eval/return_mean": (-3.2491672666274014, -1.6800296801199368),
    "eval/ori_return_mean": (-3.2491672666274014, -1.6800296801199368),
    "eval/energy_mean": (0.4765260434058513, 0.2526458661756247),
    "train/critic_loss": (48.543495178222656, 9.840677261352539),
    "train/actor_loss": (3.8728458881378174, -0.5215555429458618),
    "train/alpha": (0.9519942998886108, 0.8470058441162109),
}
#: synergy.csv row of the final checkpoint at commit d9f055c (Checkpoint, Surface Area, P, PI, E, PP, PPI,
#: Spatial area).
PINNED_SYNERGY_ROW: tuple[str, ...] = (
    "C2",
    "2.2957787798991762",
    "-1.174793456921158",
    "-5.85019235657929",
    "0.20081279132641722",
    "-0.7150328482837047",
    "-3.5606937364932745",
    "4.870380525717528",
)


def _config(results: Path) -> PipelineConfig:
    train = TrainConfig(env_id="HalfCheetah-Energy0-v0", algo="sac", algo_config=SACConfig(hidden=(8, 8)),
                        seeds=(1,), epochs=2, checkpoint_every=1, experiment="pinned", results=str(results),
                        epoch_length=300, batch_size=32, warmup_steps=100, buffer_size=1000, eval_episodes=1)
    return PipelineConfig(
        train=train,
        collect=CollectConfig(n_episodes=5, n_steps=100, seed=500),
        analysis={"window": "fixed", "start": 0, "length": 40, "desired_dist": None, "x_speed_index": None,
                  "n_episodes": 5, "n_components": 4},
        stages=("train", "collect", "analyze"),
    )


def run_pinned(results: Path) -> tuple[dict[str, tuple[float, ...]], list[str]]:
    config = _config(results)
    run_pipeline(config, progress=Progress(None))
    run = config.run_dirs()[0]
    with open(run / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    curve = {k: tuple(float(r[k]) for r in rows) for k in PINNED_CURVE}
    with open(run / "synergy.csv", newline="") as f:
        rows = list(csv.reader(f))
    return curve, rows[1]


def test_seed1_curve_and_synergy_row_are_unchanged(tmp_path) -> None:
    curve, synergy_row = run_pinned(tmp_path)
    for key, want in PINNED_CURVE.items():
        assert curve[key] == pytest.approx(want, rel=1e-9, abs=1e-12), key
    assert synergy_row[0] == PINNED_SYNERGY_ROW[0]
    got = [float(v) for v in synergy_row[1:]]
    assert got == pytest.approx([float(v) for v in PINNED_SYNERGY_ROW[1:]], rel=1e-9, abs=1e-12)


if __name__ == "__main__":  # print the numbers to pin: python tests/experiments/test_pinned_numbers.py
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        curve, row = run_pinned(Path(tmp))
    print(repr(curve))
    print(repr(row))
    sys.exit(0)
