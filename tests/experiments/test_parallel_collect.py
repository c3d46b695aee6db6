"""Collecting several runs side by side in child processes gives the files of collecting them one by one.

One module fixture trains two seeds of a tiny SAC on the suite's test cheetah, an env id registered at run
time (so the children must be handed its registration); each test collects a copy of that experiment.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from motorsynergy import MotorsynergyError
from motorsynergy.experiments import PipelineConfig, Progress, run_pipeline
from motorsynergy.experiments.collect import run_label
from motorsynergy.experiments.parallel_collect import (
    PROCESSES_ENV,
    _specs_for_children,
    collect_processes,
    collect_runs,
)
from motorsynergy.rl import SACConfig, TrainConfig
from motorsynergy.rollouts import CollectConfig
from motorsynergy.rundata import rollout_path
from rollout_helpers import assert_same_rollouts, register_test_env

COLLECT = CollectConfig(n_episodes=3, n_steps=60, seed=500)
EPOCHS = (1, 2)


@pytest.fixture(scope="module")
def experiment(tmp_path_factory) -> list[Path]:
    """The two trained runs (checkpoints only: nothing collected yet)."""
    results = tmp_path_factory.mktemp("results")
    train = TrainConfig(env_id=register_test_env(), algo="sac", algo_config=SACConfig(hidden=(8, 8)), seeds=(1, 2),
                        epochs=2, checkpoint_every=1, experiment="par", results=str(results), epoch_length=200,
                        batch_size=16, warmup_steps=100, buffer_size=1000, eval_episodes=0)
    config = PipelineConfig(train=train, collect=COLLECT, stages=("train",))
    run_pipeline(config, progress=Progress(None))
    return config.run_dirs()


def _copy(runs: list[Path], where: Path) -> list[Path]:
    root = runs[0].parents[3]
    shutil.copytree(root, where)
    return [where / run.relative_to(root) for run in runs]


def test_side_by_side_equals_one_by_one_bit_for_bit(experiment, tmp_path) -> None:
    alone, together = _copy(experiment, tmp_path / "a"), _copy(experiment, tmp_path / "b")
    first = collect_runs(alone, COLLECT, progress=Progress(None), processes=1)
    events = []
    second = collect_runs(together, COLLECT, progress=Progress(None, on_event=events.append), processes=2)
    assert list(first) == list(second) == [run_label(run) for run in alone]
    assert all(first[k].collected == second[k].collected == list(EPOCHS) for k in first)
    # the children's progress reached the parent's Progress: every checkpoint of both runs, then each finish
    done = {(e.run, e.detail) for e in events if e.stage == "collect" and e.action == "done"}
    assert done == {(run_label(run), f"checkpoint {epoch}") for run in together for epoch in EPOCHS}
    assert sum(e.action == "finish" for e in events) == 2
    assert any("2 processes side by side" in e.detail for e in events)
    for a, b in zip(alone, together, strict=True):
        assert_same_rollouts(a, b, EPOCHS)
    again = collect_runs(together, COLLECT, progress=Progress(None), processes=2)  # all current: nothing redone
    assert all(not r.collected and r.skipped == list(EPOCHS) for r in again.values())


def test_an_error_in_one_run_is_raised_after_the_other_run_is_collected(experiment, tmp_path) -> None:
    runs = _copy(experiment, tmp_path / "c")
    policy = runs[0] / "checkpoints" / "000002" / "policy.npz"
    policy.write_bytes(policy.read_bytes()[:100])
    with pytest.raises(MotorsynergyError, match="truncated or corrupt"):
        collect_runs(runs, COLLECT, progress=Progress(None), processes=2)
    assert rollout_path(runs[0], 1).is_file() and not rollout_path(runs[0], 2).exists()
    assert all(rollout_path(runs[1], epoch).is_file() for epoch in EPOCHS)


def test_processes_follow_runs_cores_and_the_cap(monkeypatch) -> None:
    import os

    cores = len(os.sched_getaffinity(0))
    monkeypatch.delenv(PROCESSES_ENV, raising=False)
    assert collect_processes(1) == 1 and collect_processes(1000) == cores
    monkeypatch.setenv(PROCESSES_ENV, "1")
    assert collect_processes(8) == 1
    monkeypatch.setenv(PROCESSES_ENV, "not a number")  # ignored: the cap only ever lowers the count
    assert collect_processes(1000) == cores


def test_a_reward_term_added_at_run_time_keeps_collection_in_this_process(experiment) -> None:
    from motorsynergy.tasks.terms import RewardTerm, register_term, unregister_term

    assert _specs_for_children(experiment) is not None  # the test env's registration is handed over
    register_term(RewardTerm("reward_test_parallel", "test_parallel_weight", raw=lambda env, a, d: 0.0))
    try:
        assert _specs_for_children(experiment) is None
    finally:
        unregister_term("reward_test_parallel")


def test_ctrl_c_stops_every_child_and_a_rerun_finishes(tmp_path) -> None:
    """``motorsynergy collect <experiment>`` interrupted while two children collect: it exits 130 at once,
    leaves no child behind and no half-written file, and the same command then collects what is missing."""
    import os
    import signal
    import subprocess
    import sys
    import time

    train = TrainConfig(env_id="HalfCheetah-Energy0-v0", algo="sac", algo_config=SACConfig(hidden=(8, 8)),
                        seeds=(1, 2), epochs=4, checkpoint_every=1, experiment="ctrlc", results=str(tmp_path),
                        epoch_length=100, batch_size=16, warmup_steps=50, buffer_size=1000, eval_episodes=0)
    config = PipelineConfig(train=train, stages=("train",))
    run_pipeline(config, progress=Progress(None))
    experiment = config.experiment_dir
    argv = [sys.executable, "-m", "motorsynergy", "collect", str(experiment), "--episodes", "10",
            "--steps", "1000"]
    env = {**os.environ, PROCESSES_ENV: "2"}
    log = tmp_path / "collect.log"
    with open(log, "wb") as handle:
        # SIGINT at its default in the child: a test worker (pytest-xdist) may ignore it, and Python then
        # installs no KeyboardInterrupt handler in a child that inherits that
        process = subprocess.Popen(argv, stdout=handle, stderr=subprocess.STDOUT, env=env,
                                   preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        deadline = time.monotonic() + 240
        while "checkpoint 1 (1/4)" not in log.read_text() and process.poll() is None:
            assert time.monotonic() < deadline, log.read_text()
            time.sleep(0.05)
        assert process.poll() is None, log.read_text()  # still collecting
        children = {int(pid) for pid in subprocess.run(["pgrep", "-P", str(process.pid)], capture_output=True,
                                                        text=True).stdout.split()}
        process.send_signal(signal.SIGINT)
        started = time.monotonic()
        assert process.wait(timeout=60) == 130, log.read_text()
        assert time.monotonic() - started < 30
    text = log.read_text()
    assert "2 processes side by side" in text and "interrupted" in text
    time.sleep(0.5)
    for pid in children:  # the spawned children are gone too
        assert not Path(f"/proc/{pid}").exists() or "zombie" in Path(f"/proc/{pid}/status").read_text().lower()
    runs = config.run_dirs()
    assert not [p for run in runs for p in (run / "rollouts").glob("*") if not p.name.endswith(".npz")]
    assert subprocess.run(argv, env=env, capture_output=True).returncode == 0
    assert all(rollout_path(run, epoch).is_file() for run in runs for epoch in range(1, 5))
