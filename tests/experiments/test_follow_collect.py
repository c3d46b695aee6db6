"""Collecting checkpoints while a run trains gives the files of the collect stage, and only grid checkpoints.

One module fixture trains a tiny SAC (3 epochs, a checkpoint each) on the suite's test cheetah, an env id
registered at run time (so the child must be handed its registration). A test "trains" a copy of it by
moving its checkpoints into place one at a time, as the trainer renames each into place complete, while
:func:`collect_while_training` runs.
"""

from __future__ import annotations

import json
import multiprocessing
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from motorsynergy.experiments import PipelineConfig, Progress, follow_collect, run_pipeline
from motorsynergy.experiments.collect import collect_run
from motorsynergy.experiments.follow_collect import collect_while_training, follow_processes
from motorsynergy.experiments.manifest import Manifest
from motorsynergy.experiments.parallel_collect import PROCESSES_ENV
from motorsynergy.rl import SACConfig, TrainConfig
from motorsynergy.rollouts import CollectConfig
from motorsynergy.rundata import rollout_path
from rollout_helpers import assert_same_rollouts, register_test_env

COLLECT = CollectConfig(n_episodes=3, n_steps=60, seed=500)


def _train_config(results: Path, experiment: str, epochs: int = 3) -> TrainConfig:
    return TrainConfig(env_id=register_test_env(), algo="sac", algo_config=SACConfig(hidden=(8, 8)), seeds=(1,),
                       epochs=epochs, checkpoint_every=1, experiment=experiment, results=str(results),
                       epoch_length=200, batch_size=16, warmup_steps=100, buffer_size=1000, eval_episodes=0)


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """A trained run with checkpoints 1, 2, 3 and nothing collected; its run.json says the grid is 2 and 3
    (every 2nd epoch and the last), so checkpoint 1 is off the grid, like an interruption's checkpoint."""
    config = PipelineConfig(train=_train_config(tmp_path_factory.mktemp("results"), "follow"), collect=COLLECT,
                            stages=("train",))
    run_pipeline(config, progress=Progress(None))
    run = config.run_dirs()[0]
    meta = json.loads((run / "run.json").read_text())
    meta["config"]["checkpoint_every"] = 2
    (run / "run.json").write_text(json.dumps(meta))
    return run


def _copy(run: Path, where: Path) -> Path:
    shutil.copytree(run, where / "seed-1")
    return where / "seed-1"


def _wait_for(path: Path, seconds: float = 120.0) -> None:
    deadline = time.monotonic() + seconds
    while not path.is_file():
        assert time.monotonic() < deadline, f"{path} was not collected within {seconds} s"
        time.sleep(0.05)


def _wait_for_record(run: Path, epoch: int, seconds: float = 120.0) -> None:
    """Until the manifest records the checkpoint's rollout file (written just after the file itself)."""
    deadline = time.monotonic() + seconds
    while Manifest(run).entry("rollouts", f"{epoch:06d}") is None:
        assert time.monotonic() < deadline, f"checkpoint {epoch} of {run} was not recorded within {seconds} s"
        time.sleep(0.05)


def test_grid_checkpoints_are_collected_as_they_appear_bit_for_bit(trained, tmp_path) -> None:
    reference = _copy(trained, tmp_path / "ref")
    assert collect_run(reference, COLLECT, progress=Progress(None)).collected == [2, 3]
    run = _copy(trained, tmp_path / "live")
    staged = tmp_path / "staged"
    shutil.move(run / "checkpoints", staged)
    (run / "checkpoints").mkdir()
    lines = []
    progress = Progress(None, on_event=lambda event: lines.append(event.detail))
    with collect_while_training([run], [register_test_env()], COLLECT, progress=progress, processes=1):
        for epoch in (1, 2, 3):  # the trainer renames each checkpoint into place complete
            (staged / f"{epoch:06d}").rename(run / "checkpoints" / f"{epoch:06d}")
            if epoch > 1:
                _wait_for(rollout_path(run, epoch))
        assert not rollout_path(run, 1).exists()  # off the grid: kept for resuming, never collected
    assert not multiprocessing.active_children()
    assert "collecting checkpoints while training (1 process)" in lines
    assert lines[-1] == "2 checkpoints collected while training"
    assert_same_rollouts(reference, run, (2, 3))
    after = collect_run(run, COLLECT, progress=Progress(None))  # the collect stage that follows: all current
    assert after.collected == [] and after.skipped == [2, 3]


def test_the_collect_stage_reports_current_files_first_and_counts_only_the_rest_as_left(trained, tmp_path) -> None:
    """Checkpoint 2 collected already (as while training), 1 and 3 not: the stage says 2 is done before it
    collects anything, and the time left after the first collection counts one checkpoint, not two."""
    run = _copy(trained, tmp_path / "run")
    assert collect_run(run, COLLECT, epochs=[2], progress=Progress(None)).collected == [2]
    events = []
    report = collect_run(run, COLLECT, all_checkpoints=True, progress=Progress(None, on_event=events.append))
    assert report.skipped == [2] and report.collected == [1, 3]
    items = [e for e in events if e.action in ("skip", "done")]
    assert [(e.action, e.detail) for e in items] == [("skip", "checkpoint 2"), ("done", "checkpoint 1"),
                                                      ("done", "checkpoint 3")]
    first = items[1]
    assert first.eta == pytest.approx(first.seconds)  # one checkpoint (3) left at the first one's rate
    assert items[2].eta == 0


def test_an_interrupt_stops_the_child_at_once_and_leaves_no_partial_file(trained, tmp_path) -> None:
    run = _copy(trained, tmp_path / "int")
    slow = CollectConfig(n_episodes=3, n_steps=4000, seed=500)  # long enough to be stopped in the middle
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        with collect_while_training([run], [register_test_env()], slow, progress=Progress(None), processes=1):
            _wait_for_record(run, 2)
            raise KeyboardInterrupt  # while checkpoint 3 is being rolled out
    assert time.monotonic() - started < 120
    assert not multiprocessing.active_children()
    assert not list((run / "rollouts").glob(".*"))  # no temporary file left behind
    report = collect_run(run, slow, progress=Progress(None))
    assert report.skipped == [2] and report.collected == [3]


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, ended but not yet reaped by its new parent, does not)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "\nState:\tZ" not in status


def test_a_killed_pipeline_leaves_no_child_polling(trained, tmp_path) -> None:
    run = _copy(trained, tmp_path / "kill")
    collect_run(run, COLLECT, progress=Progress(None))  # nothing left to collect: the child only polls
    code = textwrap.dedent(f"""
        import multiprocessing, os, signal, sys, time
        sys.path.insert(0, {str(Path(__file__).parents[1])!r})
        from rollout_helpers import assert_same_rollouts, register_test_env
        from motorsynergy.experiments.follow_collect import collect_while_training
        from motorsynergy.experiments.progress import Progress
        from motorsynergy.rollouts import CollectConfig

        if __name__ == "__main__":
            config = CollectConfig(n_episodes=3, n_steps=60, seed=500)
            with collect_while_training([{str(run)!r}], [register_test_env()], config, progress=Progress(None)):
                print(*[child.pid for child in multiprocessing.active_children()], flush=True)
                time.sleep(3)
                os.kill(os.getpid(), signal.SIGKILL)  # the pipeline dies without a word to its child
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    (pid,) = map(int, proc.stdout.split())
    deadline = time.monotonic() + 60
    while _alive(pid):
        assert time.monotonic() < deadline, "the orphaned child kept polling"
        time.sleep(0.1)


def test_follow_processes_leaves_the_training_its_cores(monkeypatch) -> None:
    monkeypatch.setattr(follow_collect, "usable_cores", lambda: 8)
    monkeypatch.delenv(PROCESSES_ENV, raising=False)
    assert follow_processes(3) == 3 and follow_processes(10) == 6
    assert follow_processes(3, training_cores=0) == 3
    monkeypatch.setenv(PROCESSES_ENV, "3")  # reproduce's share of the cores for one job
    assert follow_processes(3) == 1
    monkeypatch.setenv(PROCESSES_ENV, "2")
    assert follow_processes(3) == 0
    monkeypatch.setattr(follow_collect, "usable_cores", lambda: 2)
    monkeypatch.delenv(PROCESSES_ENV)
    assert follow_processes(1) == 0  # a 2-core machine: the training keeps both busy


def test_a_pipeline_collecting_while_training_writes_the_same_files(tmp_path) -> None:
    runs = []
    for follow in (0, 1):
        config = PipelineConfig(train=_train_config(tmp_path / f"r{follow}", "p", epochs=2), collect=COLLECT,
                                analysis={"window": "fixed", "start": 0, "length": 40, "desired_dist": None,
                                          "x_speed_index": None, "n_components": 3}, stages=("train", "collect"))
        events = []
        report = run_pipeline(config, progress=Progress(None, on_event=events.append),
                              collect_during_training=follow)
        (run,) = config.run_dirs()
        label = next(iter(report.collected))
        assert sorted(report.collected[label].collected + report.collected[label].skipped) == [1, 2]
        assert any("collected while training" in e.detail for e in events) == bool(follow)
        runs.append(run)
    assert_same_rollouts(runs[0], runs[1], (1, 2))


def test_motorsynergy_run_collects_while_training_where_cores_are_free(monkeypatch, tmp_path, capsys) -> None:
    """The command's wiring: with cores to spare (here pretended), ``run`` starts the child and says so."""
    from motorsynergy.cli import main

    monkeypatch.setattr(follow_collect, "usable_cores", lambda: 4)
    monkeypatch.delenv(PROCESSES_ENV, raising=False)
    analysis = {"window": "fixed", "start": 0, "length": 40, "desired_dist": None, "x_speed_index": None,
                "n_episodes": 3, "n_components": 3}
    assert main(["run", "--env", register_test_env(), "--seeds", "1", "--epochs", "2", "--checkpoint-every", "1",
                 "--experiment", "cli", "--results", str(tmp_path), "--epoch-length", "200", "--batch-size", "16",
                 "--warmup-steps", "100", "--buffer-size", "1000", "--eval-episodes", "0", "--hidden", "8",
                 "--episodes", "3", "--steps", "60", "--analysis", json.dumps(analysis)]) == 0
    out = capsys.readouterr().out
    assert "collecting checkpoints while training (1 process)" in out
    assert "checkpoints collected while training" in out
    assert not multiprocessing.active_children()
    run = tmp_path / "cli" / register_test_env() / "sac" / "seed-1"
    assert rollout_path(run, 1).is_file() and rollout_path(run, 2).is_file() and (run / "synergy.csv").is_file()

