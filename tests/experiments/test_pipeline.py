"""The pipeline end to end on a tiny real run: train -> collect -> analyze -> summarize, resumable.

One module fixture trains two seeds of SAC (16x16 networks, 2 epochs of 1000 steps, a checkpoint
per epoch) on HalfCheetah-v5 with the contract's info terms, and is interrupted once during
training; every test works on a copy of that experiment.
"""

from __future__ import annotations

import csv
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from rollout_helpers import register_test_env

pytest.importorskip("motorsynergy.rl", reason="the rl layer (issue 4) is not merged yet")
pytest.importorskip("motorsynergy.synergy", reason="the synergy layer (issue 2) is not merged yet")

from motorsynergy import MotorsynergyError
from motorsynergy.cli import main
from motorsynergy.experiments import PipelineConfig, Progress, run_pipeline
from motorsynergy.experiments.manifest import Manifest
from motorsynergy.rl import SACConfig, TrainConfig
from motorsynergy.rollouts import CollectConfig, collect_checkpoint
from motorsynergy.rundata import checkpoint_dir, load_rollouts, rollout_path

SEEDS = (1, 2)
EPOCHS = 2
COLLECT = CollectConfig(n_episodes=10, n_steps=100, seed=500)
#: a fixed window over the start of the 100-step rollouts, where even a barely trained cheetah still moves
#: (the HC distance window needs 1000-step episodes)
ANALYSIS = {"window": "fixed", "start": 0, "length": 40, "desired_dist": None, "x_speed_index": None}
SYNERGY_COLUMNS = ["Checkpoint", "Surface Area", "P", "PI", "E", "PP", "PPI", "Spatial area"]


def _config(results: Path, hidden=(16, 16)) -> PipelineConfig:
    train = TrainConfig(env_id=register_test_env(), algo="sac", algo_config=SACConfig(hidden=hidden), seeds=SEEDS,
                        epochs=EPOCHS, checkpoint_every=1, experiment="tiny", results=str(results),
                        epoch_length=1000, batch_size=32, warmup_steps=200, buffer_size=4000, eval_episodes=0)
    return PipelineConfig(train=train, collect=COLLECT, analysis=ANALYSIS)


def _files(root: Path) -> dict[str, int]:
    """Every file below ``root`` with its modification time (ns): what a re-run must leave alone."""
    return {p.relative_to(root).as_posix(): p.stat().st_mtime_ns for p in sorted(root.rglob("*")) if p.is_file()}


def _interrupt_at(stage: str, action: str, text: str):
    def hook(event):
        if event.stage == stage and event.action == action and text in f"{event.run} {event.detail}":
            raise KeyboardInterrupt(f"test interrupt at {stage} {text}")

    return hook


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """Train (interrupted once in epoch 2, then resumed), collect, analyse, summarise."""
    results = tmp_path_factory.mktemp("results")
    config = _config(results)
    with pytest.raises(KeyboardInterrupt):
        run_pipeline(config, progress=Progress(None, _interrupt_at("train", "done", "epoch 2")))
    runs = config.run_dirs()
    assert all(checkpoint_dir(r, 1).is_dir() and not checkpoint_dir(r, 2).exists() for r in runs)
    before = {r: _files(checkpoint_dir(r, 1)) for r in runs}
    out = io.StringIO()
    report = run_pipeline(config, progress=Progress(out))
    return {"results": results, "config": config, "report": report, "epoch1_files": before, "log": out.getvalue()}


def _copy(trained, tmp_path) -> PipelineConfig:
    shutil.copytree(trained["results"], tmp_path / "results")
    return _config(tmp_path / "results")


def test_interrupted_training_resumes_without_redoing_the_finished_epoch(trained):
    report = trained["report"]
    assert report.trained == list(SEEDS)
    for run in trained["config"].run_dirs():
        # epoch 1 was not retrained; only its replay buffer is gone, now that checkpoint 2 holds the newest one
        assert "buffer.npz" in trained["epoch1_files"][run]
        kept = {k: v for k, v in trained["epoch1_files"][run].items() if k != "buffer.npz"}
        assert _files(checkpoint_dir(run, 1)) == kept
        assert (checkpoint_dir(run, 2) / "buffer.npz").is_file()
        assert json.loads((run / "run.json").read_text())["status"] == "complete"
    assert "resuming after epoch 1" in trained["log"]


def test_end_to_end_tiny_run_produces_rollouts_and_synergy_tables(trained):
    config = trained["config"]
    for run in config.run_dirs():
        for epoch in (1, 2):
            ro = load_rollouts(rollout_path(run, epoch))
            assert ro.epoch == epoch
            assert ro.actions.shape == (10, 100, 6) and ro.observations.shape == (10, 100, 17)
            np.testing.assert_array_equal(ro.reset_seeds, 500 + np.arange(10))
            assert np.isfinite(ro.actions).all() and np.abs(ro.actions).max() <= 1.0
            assert {"ori_reward", "energy", "reward_forward"} <= set(ro.info)
            assert np.isfinite([ro.stats["ori_return_mean"], ro.stats["energy_mean"]]).all()
        with open(run / "synergy.csv", newline="") as handle:
            rows = list(csv.reader(handle))
        assert rows[0] == SYNERGY_COLUMNS
        assert [r[0] for r in rows[1:]] == ["C2", "C1"]  # final checkpoint first (reference order)
        p_final = float(rows[1][2])
        assert p_final == pytest.approx(load_rollouts(rollout_path(run, 2)).stats["ori_return_mean"])
        assert 0.0 <= float(rows[1][7]) <= 5.0  # spatial area over D = 6 components lies in [0, D - 1]
    with open(config.experiment_dir / "summary.csv", newline="") as handle:
        summary = list(csv.DictReader(handle))
    assert [r["algorithm"] for r in summary] == ["SAC"]  # no all-NaN row for TD3, which was not run
    assert summary[0]["env_id"] == config.env_id
    assert "Corr SA_PI std" in summary[0] and not any(k.startswith("corr") for k in summary[0])


def test_a_second_run_redoes_nothing(trained, tmp_path):
    config = _copy(trained, tmp_path)
    before = _files(config.experiment_dir)
    report = run_pipeline(config, progress=Progress(None))
    assert report.trained == [] and report.train_skipped == list(SEEDS)
    assert all(not c.collected and len(c.skipped) == EPOCHS for c in report.collected.values())
    assert not any(report.analyzed.values()) and not report.summarized
    assert _files(config.experiment_dir) == before


def test_recollecting_a_checkpoint_with_its_recorded_seeds_is_identical(trained):
    run = trained["config"].run_dirs()[0]
    stored = load_rollouts(rollout_path(run, 2))
    again = collect_checkpoint(checkpoint_dir(run, 2), COLLECT, reset_seeds=stored.reset_seeds)
    for name in ("actions", "applied_actions", "observations", "lengths", "reset_seeds"):
        np.testing.assert_array_equal(getattr(again, name), getattr(stored, name), err_msg=name)
    for key, value in stored.info.items():
        np.testing.assert_array_equal(again.info[key], value, err_msg=key)


def test_truncated_or_corrupt_rollouts_are_reported_then_recollected(trained, tmp_path):
    config = _copy(trained, tmp_path)
    run1, run2 = config.run_dirs()
    truncated, corrupt = rollout_path(run1, 2), rollout_path(run2, 1)
    originals = {p: load_rollouts(p) for p in (truncated, corrupt)}
    truncated.write_bytes(truncated.read_bytes()[: truncated.stat().st_size // 2])
    data = bytearray(corrupt.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 64] = bytes(64)
    corrupt.write_bytes(bytes(data))
    untouched = _files(checkpoint_dir(run1, 1).parent.parent / "rollouts")
    out = io.StringIO()
    report = run_pipeline(config, progress=Progress(out))
    log = out.getvalue()
    assert f"{truncated.name} is truncated or corrupt" in log and "collecting it again" in log
    assert list(report.collected["MotorsynergyTestCheetah-v0/sac/seed-1"].redone) == [2]
    assert list(report.collected["MotorsynergyTestCheetah-v0/sac/seed-2"].redone) == [1]
    for path, original in originals.items():
        back = load_rollouts(path)  # loads again, and holds what the deterministic collection gave first
        np.testing.assert_array_equal(back.actions, original.actions)
        np.testing.assert_array_equal(back.observations, original.observations)
    assert _files(run1 / "rollouts")["000001.npz"] == untouched["000001.npz"]  # the good file was kept
    assert report.trained == []


def test_interrupted_collection_is_completed_by_running_again(trained, tmp_path):
    config = _copy(trained, tmp_path)
    run1, run2 = config.run_dirs()
    shutil.rmtree(run2 / "rollouts")
    for run in (run1, run2):
        (run / "synergy.csv").unlink()
    keep = _files(run1 / "rollouts")
    with pytest.raises(KeyboardInterrupt):
        run_pipeline(config, progress=Progress(None, _interrupt_at("collect", "done", "seed-2 checkpoint 1")))
    assert rollout_path(run2, 1).is_file() and not rollout_path(run2, 2).exists()
    first = rollout_path(run2, 1).stat().st_mtime_ns
    report = run_pipeline(config, progress=Progress(None))
    assert report.collected["MotorsynergyTestCheetah-v0/sac/seed-1"].skipped == [1, 2]
    assert report.collected["MotorsynergyTestCheetah-v0/sac/seed-2"].skipped == [1]
    assert report.collected["MotorsynergyTestCheetah-v0/sac/seed-2"].collected == [2]
    assert rollout_path(run2, 1).stat().st_mtime_ns == first and _files(run1 / "rollouts") == keep
    assert all(report.analyzed.values()) and (run1 / "synergy.csv").is_file()


def test_changed_collection_settings_make_rollouts_stale(trained, tmp_path, capsys):
    config = _copy(trained, tmp_path)
    run = config.run_dirs()[0]
    code = main(["collect", str(run), "--episodes", "10", "--steps", "50", "--seed", "500", "--epochs", "2"])
    assert code == 0
    assert "stale" in capsys.readouterr().out
    assert load_rollouts(rollout_path(run, 2)).actions.shape == (10, 50, 6)
    # the CLI on the whole experiment with the original settings: only that file is collected again
    code = main(["collect", str(config.experiment_dir), "--episodes", "10", "--steps", "100", "--seed", "500"])
    assert code == 0
    printed = capsys.readouterr().out
    assert printed.count("stale") == 1 and "2 collected" not in printed


def test_run_command_finishes_the_pipeline(trained, tmp_path, capsys):
    config = _copy(trained, tmp_path)
    for run in config.run_dirs():
        (run / "synergy.csv").unlink()
    argv = ["run", "--env", config.env_id, "--seeds", "1", "2", "--epochs", "2", "--checkpoint-every", "1",
            "--experiment", "tiny", "--results", config.results, "--episodes", "10", "--steps", "100",
            "--collect-seed", "500", "--stages", "collect", "analyze", "summarize",
            "--analysis", json.dumps(ANALYSIS)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "[analyze]" in printed and "synergy.csv (1/1)" in printed
    assert all((run / "synergy.csv").is_file() for run in config.run_dirs())


def test_a_run_trained_differently_is_never_retrained_over(trained, tmp_path):
    config = _copy(trained, tmp_path)
    changed = _config(Path(config.results), hidden=(32, 32))
    refused = r"trained with a different config: algo_config: .*16, 16.*32, 32"
    with pytest.raises(MotorsynergyError, match=refused) as info:
        run_pipeline(changed, progress=Progress(None))
    # the way out for each command that runs a pipeline: run's --experiment, reproduce's --results
    fix = info.value.fix or ""
    assert "--experiment name (motorsynergy run)" in fix and "--results folder (reproduce)" in fix
    # more epochs with the same config resume the runs instead (not run here: it would train)


def test_collect_on_an_experiment_skips_runs_without_checkpoints(trained, tmp_path, capsys):
    config = _copy(trained, tmp_path)
    imported = config.experiment_dir / "VA-Energy0-v0" / "sac" / "seed-r1"
    imported.mkdir(parents=True)
    (imported / "run.json").write_text(json.dumps({"env_id": "VA-Energy0-v0", "status": "imported"}))
    argv = ["collect", str(config.experiment_dir), "--episodes", "10", "--steps", "100", "--seed", "500"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "seed-r1  no checkpoints (imported or not trained yet): skipped" in printed
    assert printed.count("(0 collected, 2 already done)") == 2


def test_a_run_recorded_before_a_field_existed_is_not_refused(trained, tmp_path):
    """A version that adds a training field (updates_per_call) must not refuse the runs an older one trained."""
    config = _copy(trained, tmp_path)
    for run in config.run_dirs():
        manifest = Manifest(run)
        record = manifest.data["train"]["config"]
        record["config"].pop("updates_per_call")  # as an older version wrote it
        record["fingerprint"] = "older"
        manifest.save()
    report = run_pipeline(config, progress=Progress(None))
    assert report.trained == []  # nothing retrained, nothing refused
