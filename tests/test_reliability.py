"""The catalogue of bad inputs and faults (issue "trustworthy runs"): one case per item.

Every case asserts the exit status, that the one-line message names what is wrong, where and the
fix, and that nothing already on disk was changed or lost. Two tiny experiments are trained once
per module and copied for each case: a Pendulum ``train`` run (3 epochs of 100 steps, checkpoints
every 2, latest buffer kept) and a two-seed ``run`` pipeline on the test cheetah, interrupted by a
real SIGINT after epoch 1 of 4 (grid of 2: an off-grid resume checkpoint at epoch 1), then resumed.
The lock case uses a second, real process that holds the lock and is then killed with SIGKILL.
Kill -9 during ``train``, corrupt checkpoints and pickle-bearing files are covered in
rl/test_resume.py, rl/test_checkpoint.py and synergy/test_legacy.py; this module adds the cases of
the pipeline and of the new checks.
"""

from __future__ import annotations

import csv
import errno
import io
import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from motorsynergy.cli import main
from motorsynergy.experiments import PipelineConfig, Progress, run_pipeline
from motorsynergy.fileio import LOCK_NAME, atomic_directory, atomic_write_text, folder_lock
from motorsynergy.rl import SACConfig, TrainConfig
from motorsynergy.rollouts import CollectConfig
from motorsynergy.rundata import checkpoint_dir, rollout_path, run_dir
from motorsynergy.synergy.safe_npy import check_plain, read_npy
from rollout_helpers import register_test_env

SRC = Path(__file__).resolve().parents[1] / "src"
TRAIN = ["train", "--env", "Pendulum-v1", "--epochs", "3", "--epoch-length", "100", "--checkpoint-every", "2",
         "--hidden", "8", "--batch-size", "16", "--buffer-size", "1000", "--warmup-steps", "50",
         "--eval-episodes", "0", "--no-progress", "--save-latest-buffer"]
ANALYSIS = {"window": "fixed", "start": 0, "length": 40, "desired_dist": None, "x_speed_index": None}
RUN_FLAGS = ["--seeds", "1", "2", "--epochs", "4", "--checkpoint-every", "2", "--experiment", "tiny",
             "--epoch-length", "100", "--batch-size", "16", "--warmup-steps", "50", "--buffer-size", "1000",
             "--eval-episodes", "0", "--hidden", "8", "--episodes", "10", "--steps", "50", "--collect-seed", "7",
             "--analysis", json.dumps(ANALYSIS)]


def _snapshot(root: Path) -> dict[str, bytes]:
    """Every file below ``root`` with its bytes (the lock files, empty by design, included)."""
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def _fails(capsys, argv: list[str], *words: str) -> str:
    """Run the CLI, expect exit 2 and one line naming ``words`` and a fix; return the message."""
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "error:" in err and "fix:" in err and "Traceback" not in err, err
    for word in words:
        assert word in err, (word, err)
    return err


def _pipeline(results: Path, seeds=(1, 2), stages=None) -> PipelineConfig:
    train = TrainConfig(env_id=register_test_env(), algo="sac", algo_config=SACConfig(hidden=(8,)), seeds=seeds,
                        epochs=4, checkpoint_every=2, experiment="tiny", results=str(results), epoch_length=100,
                        batch_size=16, warmup_steps=50, buffer_size=1000, eval_episodes=0)
    extra = {"stages": stages} if stages else {}
    return PipelineConfig(train=train, collect=CollectConfig(n_episodes=10, n_steps=50, seed=7), analysis=ANALYSIS,
                          **extra)


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """A finished Pendulum ``train`` run (checkpoints 2 and 3); returns its results folder."""
    results = tmp_path_factory.mktemp("train")
    old = os.umask(0o022)
    try:
        assert main([*TRAIN, "--results", str(results)]) == 0
    finally:
        os.umask(old)
    return results


@pytest.fixture
def train_copy(trained, tmp_path) -> tuple[Path, Path]:
    """``(results, run folder)`` of a private copy of the trained run."""
    results = tmp_path / "results"
    shutil.copytree(trained, results)
    return results, run_dir(results, "default", "Pendulum-v1", "sac", 1)


@pytest.fixture(scope="module")
def experiment(tmp_path_factory) -> Path:
    """The two-seed pipeline, SIGINT at the end of epoch 1 of 4 (grid 2), then run again to the end."""
    results = tmp_path_factory.mktemp("pipeline")
    sent = []

    def interrupt(event) -> None:
        if event.stage == "train" and event.action == "done" and event.detail == "epoch 1" and not sent:
            sent.append(True)
            os.kill(os.getpid(), signal.SIGINT)  # a real Ctrl-C: training checkpoints epoch 1 and stops

    with pytest.raises(KeyboardInterrupt):
        run_pipeline(_pipeline(results), progress=Progress(None, interrupt))
    report = run_pipeline(_pipeline(results), progress=Progress(None))
    assert report.trained == [1, 2]
    return results


@pytest.fixture
def exp_copy(experiment, tmp_path) -> Path:
    shutil.copytree(experiment, tmp_path / "results")
    return tmp_path / "results"


# -- 1. two commands on one experiment ----------------------------------------------------------


def test_1_a_second_command_fails_at_once_naming_the_holder_and_a_killed_holder_blocks_nothing(
        exp_copy, capsys) -> None:
    exp = exp_copy / "tiny"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from motorsynergy.fileio import folder_lock\n"
         "with folder_lock(sys.argv[1]):\n    print('held', flush=True); time.sleep(120)", str(exp)],
        env={**os.environ, "PYTHONPATH": str(SRC)}, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        before = _snapshot(exp_copy)
        started = time.monotonic()
        argv = ["run", "--env", register_test_env(), *RUN_FLAGS, "--results", str(exp_copy)]
        err = _fails(capsys, argv, f"pid {holder.pid}", str(exp / LOCK_NAME), "being written by")
        assert time.monotonic() - started < 30  # fails at once, does not wait
        assert "folder_lock" in err  # the holder's command line
        assert _snapshot(exp_copy) == before
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
        holder.stdout.close()
    # the dead holder's lock is released by the kernel: the same command now runs (all done already)
    assert main(["run", "--env", register_test_env(), *RUN_FLAGS, "--results", str(exp_copy)]) == 0
    assert _snapshot(exp_copy) == before


def test_1_locks_are_reentrant_in_one_process_and_exclusive_across_processes(tmp_path) -> None:
    with folder_lock(tmp_path / "a"), folder_lock(tmp_path / "a"):  # the pipeline, then its train stage
        code = ("import sys; from motorsynergy.fileio import folder_lock\n"
                "try:\n    with folder_lock(sys.argv[1]): pass\nexcept ValueError as e:\n    print(e)")
        out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "a")], capture_output=True, text=True,
                             env={**os.environ, "PYTHONPATH": str(SRC)}).stdout
        assert f"pid {os.getpid()}" in out
    with folder_lock(tmp_path / "a"):  # released after the outer block
        pass


# -- 2. analysis window past the end of the rollouts --------------------------------------------


def test_2_pipeline_refuses_a_window_past_the_rollouts_before_training(tmp_path, capsys) -> None:
    argv = ["run", "--env", register_test_env(), *RUN_FLAGS, "--results", str(tmp_path), "--steps", "30"]
    _fails(capsys, argv, "[0, 40)", "30 steps", "--steps 40")
    assert not any(tmp_path.iterdir())  # nothing trained, nothing written


def test_2_analyze_refuses_a_window_past_the_rollouts(exp_copy, capsys) -> None:
    run = run_dir(exp_copy, "tiny", register_test_env(), "sac", 1)
    before = _snapshot(exp_copy)
    _fails(capsys, ["analyze", str(run), "--start", "20", "--length", "40"], "[20, 60)", "50 steps", "000004.npz")
    assert _snapshot(exp_copy) == before
    with open(run / "synergy_long.csv") as f:  # what was recorded is what was computed
        lengths = {r["value"] for r in csv.DictReader(f) if r["metric"] == "window/length"}
    assert lengths == {"40.0"}


# -- 3. resume with changed settings; --override ------------------------------------------------


def test_3_resume_refuses_changed_env_kwargs_naming_only_the_key(train_copy, capsys) -> None:
    results, _ = train_copy
    before = _snapshot(results)
    err = _fails(capsys, [*TRAIN, "--results", str(results), "--resume", "--epochs", "4",
                          "--env-kwargs", '{"g": 5.0}'], "env_kwargs.g: (unset) -> 5.0", "--override")
    assert "algo_config" not in err and "obs_dim" not in err  # only what differs
    _fails(capsys, [*TRAIN, "--results", str(results), "--resume", "--epochs", "4", "--hidden", "4"],
           "algo_config.hidden: [8] -> [4]")
    _fails(capsys, [*TRAIN, "--results", str(results), "--resume", "--override", "hidden=[4]"],
           "'hidden' cannot be overridden")
    assert _snapshot(results) == before


def test_3_4_7_override_resumes_records_the_change_and_a_missing_buffer(train_copy, capsys) -> None:
    results, run = train_copy
    (checkpoint_dir(run, 3) / "buffer.npz").unlink()  # a run resumed without its buffer must say so
    kept = _snapshot(checkpoint_dir(run, 2))
    capsys.readouterr()
    assert main([*TRAIN, "--results", str(results), "--resume", "--epochs", "4", "--override", "lr=1e-4"]) == 0
    assert "without its replay buffer" in capsys.readouterr().err
    meta = json.loads((run / "run.json").read_text())
    start, resume = meta["history"]
    assert start["event"] == "start" and start["epoch"] == 0 and start["end_status"] == "complete"
    assert resume["event"] == "resume" and resume["epoch"] == 3 and resume["buffer_restored"] is False
    assert resume["overrides"]["algo_config.actor_lr"] == {"from": 3e-4, "to": 1e-4}
    assert meta["algo_config"]["actor_lr"] == 1e-4 and resume["end_epoch"] == 4
    assert "--override lr=1e-4" in resume["command"] and resume["motorsynergy_version"]
    assert _snapshot(checkpoint_dir(run, 2)) == kept  # older checkpoints untouched


# -- 4. exact resume by default in `run`, bounded buffer disk -----------------------------------


def test_4_interrupted_pipeline_equals_an_uninterrupted_run_and_keeps_one_buffer(experiment, tmp_path) -> None:
    env = register_test_env()
    for seed in (1, 2):
        run = run_dir(experiment, "tiny", env, "sac", seed)
        with_buffer = [e for e in (1, 2, 4) if (checkpoint_dir(run, e) / "buffer.npz").is_file()]
        assert with_buffer == [4]  # only the newest checkpoint keeps its buffer
        assert all((checkpoint_dir(run, e) / "learner.npz").is_file() for e in (1, 2, 4))
        assert json.loads((run / "run.json").read_text())["history"][1]["buffer_restored"] is True
    run_pipeline(_pipeline(tmp_path, seeds=(2,), stages=("train",)), progress=Progress(None))
    with np.load(checkpoint_dir(run_dir(tmp_path, "tiny", env, "sac", 2), 4) / "learner.npz") as a, \
            np.load(checkpoint_dir(run_dir(experiment, "tiny", env, "sac", 2), 4) / "learner.npz") as b:
        assert a.files == b.files and all(np.array_equal(a[k], b[k]) for k in a.files)


def test_4_train_keeps_only_the_latest_buffer_with_its_flag(trained) -> None:
    run = run_dir(trained, "default", "Pendulum-v1", "sac", 1)
    assert not (checkpoint_dir(run, 2) / "buffer.npz").exists()
    assert (checkpoint_dir(run, 3) / "buffer.npz").is_file() and (checkpoint_dir(run, 2) / "policy.npz").is_file()


# -- 5. an interruption's off-grid checkpoint is kept but not analysed --------------------------


def test_5_off_grid_checkpoint_is_kept_for_resume_but_not_collected(experiment) -> None:
    run = run_dir(experiment, "tiny", register_test_env(), "sac", 1)
    assert checkpoint_dir(run, 1).is_dir() and not checkpoint_dir(run, 3).exists()
    assert sorted(p.name for p in (run / "rollouts").glob("*.npz")) == ["000002.npz", "000004.npz"]
    with open(run / "synergy.csv") as f:
        assert [r["Checkpoint"] for r in csv.DictReader(f)] == ["C4", "C2"]


# -- 6. integrity past the pipeline ---------------------------------------------------------------


def test_6_analyze_refuses_a_rollout_copied_over_another_epoch_or_run(exp_copy, capsys) -> None:
    env = register_test_env()
    run1, run2 = (run_dir(exp_copy, "tiny", env, "sac", s) for s in (1, 2))
    good = rollout_path(run1, 4).read_bytes()
    shutil.copy(rollout_path(run1, 2), rollout_path(run1, 4))
    before = _snapshot(exp_copy)
    _fails(capsys, ["analyze", str(run1)], "epoch 2", "000004.npz", "collect that checkpoint again")
    assert _snapshot(exp_copy) == before  # synergy.csv and its record untouched
    rollout_path(run1, 4).write_bytes(good)
    shutil.copy(rollout_path(run2, 4), rollout_path(run1, 4))
    before = _snapshot(exp_copy)
    _fails(capsys, ["analyze", str(run1)], "seed-2", "000004.npz")
    assert _snapshot(exp_copy) == before


def test_6_truncated_side_outputs_are_redone(exp_copy) -> None:
    env = register_test_env()
    run = run_dir(exp_copy, "tiny", env, "sac", 1)
    good_long = (run / "synergy_long.csv").read_bytes()
    good_final = (exp_copy / "tiny" / "summary" / env / "final_summary.csv").read_bytes()
    (run / "synergy_long.csv").write_text("checkpoint,epoch\n")
    (exp_copy / "tiny" / "summary" / env / "final_summary.csv").write_bytes(b"")
    progress = Progress(None)
    report = run_pipeline(_pipeline(exp_copy), progress=progress)
    assert report.train_skipped == [1, 2] and report.analyzed["/".join(run.parts[-3:])]
    assert report.summarized
    redone = [e.detail for e in progress.events if e.action == "redo"]
    assert any("synergy_long.csv" in d for d in redone) and any("final_summary.csv" in d for d in redone)
    assert (run / "synergy_long.csv").read_bytes() == good_long
    assert (exp_copy / "tiny" / "summary" / env / "final_summary.csv").read_bytes() == good_final


@pytest.mark.parametrize("content, words", [
    ("this is not a csv\n", ["line 1", "progress.csv header"]),
    (None, ["line 3", "malformed row"]),
])
def test_6_resume_refuses_a_bad_progress_csv(train_copy, capsys, content, words) -> None:
    results, run = train_copy
    path = run / "progress.csv"
    if content is None:
        lines = path.read_text().splitlines()
        content = "\n".join([lines[0], lines[1], "garbage,1,2", *lines[3:]]) + "\n"
    path.write_text(content)
    before = _snapshot(results)
    _fails(capsys, [*TRAIN, "--results", str(results), "--resume", "--epochs", "4"], str(path), *words)
    assert _snapshot(results) == before


@pytest.mark.parametrize("meta, words", [
    ([1, 2], ["expected a JSON object, found a list"]),
    ("seed-one", ["seed must be an integer >= 0, found 'one'"]),
])
def test_6_every_command_refuses_a_run_json_of_the_wrong_shape(exp_copy, capsys, meta, words) -> None:
    run = run_dir(exp_copy, "tiny", register_test_env(), "sac", 1)
    if meta == "seed-one":
        meta = {**json.loads((run / "run.json").read_text()), "seed": "one"}
    (run / "run.json").write_text(json.dumps(meta))
    before = _snapshot(exp_copy)
    for argv in (["analyze", str(run)], ["summarize", str(exp_copy / "tiny")],
                 ["run", "--env", register_test_env(), *RUN_FLAGS, "--results", str(exp_copy)]):
        _fails(capsys, argv, "malformed run.json", str(run / "run.json"), *words)
    assert _snapshot(exp_copy) == before


# -- 7. provenance ------------------------------------------------------------------------------


def test_7_run_json_keeps_command_version_commit_and_one_warmup(trained) -> None:
    meta = json.loads((run_dir(trained, "default", "Pendulum-v1", "sac", 1) / "run.json").read_text())
    (entry,) = meta["history"]
    assert entry["event"] == "start" and entry["epoch"] == 0 and entry["end_epoch"] == 3
    assert entry["end_status"] == "complete" and entry["buffer_restored"] is None
    for key in ("command", "motorsynergy_version", "git_commit", "git_dirty", "pid", "host", "started_at",
                "ended_at"):
        assert key in entry, key
    for key in ("command", "motorsynergy_version", "git_commit", "git_dirty"):
        assert key in meta["provenance"], key
    from motorsynergy import __version__

    assert entry["motorsynergy_version"] == __version__
    assert meta["warmup_steps"] == meta["config"]["warmup_steps"] == meta["algo_config"]["warmup_steps"] == 50


# -- 8. statistics over too few runs ------------------------------------------------------------


def test_8_across_run_correlations_are_nan_below_three_runs(experiment, capsys) -> None:
    env = register_test_env()
    with open(experiment / "tiny" / "summary" / env / "final_summary.csv") as f:
        sac = next(r for r in csv.DictReader(f) if r["Algorithms"] == "SAC")
    assert all(sac[f"Corr {s}_F{x}"] == "nan" for s in ("FSA", "DSA", "ASA") for x in ("P", "PI", "E"))
    assert sac["FSA mean"] != "nan"
    capsys.readouterr()
    assert main(["summarize", str(experiment / "tiny")]) == 0
    assert "only 2 run(s)" in capsys.readouterr().err


# -- crashes that must be clear errors ----------------------------------------------------------


def test_full_disk_during_training_is_one_clear_error_and_run_json_says_failed(tmp_path, capsys,
                                                                              monkeypatch) -> None:
    import motorsynergy.fileio as fileio

    real = fileio.os.fdopen

    def full_disk(fd, *args, **kwargs):
        handle = real(fd, *args, **kwargs)
        if "learner.npz" in os.readlink(f"/proc/self/fd/{fd}"):
            handle.close()
            raise OSError(errno.ENOSPC, "No space left on device")
        return handle

    monkeypatch.setattr(fileio.os, "fdopen", full_disk)
    _fails(capsys, [*TRAIN, "--results", str(tmp_path), "--epochs", "1"], "the disk is full", "learner.npz",
           "free disk space")
    run = run_dir(tmp_path, "default", "Pendulum-v1", "sac", 1)
    assert json.loads((run / "run.json").read_text())["status"] == "failed"
    assert not list((run / "checkpoints").glob("*"))  # no partial checkpoint left behind


def test_read_only_folder_and_results_that_is_a_file(tmp_path, capsys, monkeypatch) -> None:
    (tmp_path / "file").write_text("x")
    _fails(capsys, [*TRAIN, "--results", str(tmp_path / "file")], "a file stands where a folder is needed")
    assert (tmp_path / "file").read_text() == "x"
    import motorsynergy.fileio as fileio

    def read_only(*args, **kwargs):
        raise PermissionError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(fileio.tempfile, "mkstemp", read_only)
    _fails(capsys, [*TRAIN, "--results", str(tmp_path / "ro")], "not writable", "run.json")


@pytest.mark.parametrize("kwargs, words", [
    ('{"g": "high"}', ["rejects env kwargs", "TypeError"]),
    ('{"g": NaN}', ["non-finite env kwargs: env_kwargs.g=nan"]),
])
def test_bad_env_kwargs_are_clear_errors(tmp_path, capsys, kwargs, words) -> None:
    _fails(capsys, [*TRAIN, "--results", str(tmp_path), "--env-kwargs", kwargs], "--env-kwargs", *words)
    assert not list(tmp_path.rglob("checkpoints"))


def test_bad_environment_variable_and_env_overrides(capsys, monkeypatch) -> None:
    _fails(capsys, ["envs", "--describe", "HalfCheetah-Energy0-v0", "--set", "energy_weight=abc"], "--set",
           "energy_weight")
    monkeypatch.setenv("MUJOCO_GL", "bogus")
    _fails(capsys, ["envs"], "MUJOCO_GL='bogus'", "egl")


def test_npy_format_3_and_malformed_headers_are_refused(tmp_path, capsys) -> None:
    from numpy.lib import format as npy_format

    good = np.zeros((2, 3, 1))
    buf = io.BytesIO()
    npy_format.write_array(buf, good, version=(3, 0))
    (tmp_path / "v3.npy").write_bytes(buf.getvalue())
    bad = io.BytesIO()
    np.save(bad, good)
    (tmp_path / "bad.npy").write_bytes(bad.getvalue().replace(b"'descr'", b"'dscr'", 1))
    (tmp_path / "junk.npy").write_bytes(b"\x93NUMPY\x01\x00\x10\x00{not python}     \n")
    for name, words in (("v3.npy", ["format version 3.0", "numpy.save"]),
                        ("bad.npy", ["malformed .npy header"]), ("junk.npy", ["malformed .npy header"])):
        before = (tmp_path / name).read_bytes()
        _fails(capsys, ["synergy", str(tmp_path / name), "--type", "spatial"], name, *words)
        assert (tmp_path / name).read_bytes() == before


def test_experiment_outside_results_is_refused(tmp_path, capsys) -> None:
    (tmp_path / "results").mkdir()
    _fails(capsys, [*TRAIN, "--results", str(tmp_path / "results"), "--experiment", "../../x"], "'../../x'",
           "--experiment")
    _fails(capsys, ["run", "--env", register_test_env(), *RUN_FLAGS, "--results", str(tmp_path / "results"),
                    "--experiment", "../x"], "'../x'")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["results"]


def test_import_legacy_refuses_to_overwrite_unless_forced(tmp_path, capsys) -> None:
    from legacy_helpers import write_reference_dataset

    root, _ = write_reference_dataset(tmp_path)
    argv = ["import-legacy", str(root), "--out", str(tmp_path / "res")]
    assert main(argv) == 0
    before = _snapshot(tmp_path / "res")
    _fails(capsys, argv, "already exist", "--force")
    assert _snapshot(tmp_path / "res") == before
    assert main([*argv, "--force"]) == 0


def test_legacy_plain_data_walk_is_bounded(tmp_path, capsys) -> None:
    x: list = []
    for _ in range(40):  # 2**40 paths through 40 shared lists: a naive walk never finishes
        x = [x, x]
    blob = pickle.dumps(x)
    assert len(blob) < 1000
    started = time.monotonic()
    check_plain(x, "x")
    assert time.monotonic() - started < 1.0
    deep: list = []
    for _ in range(60):
        deep = [deep]
    with pytest.raises(ValueError, match="nested more than 50 levels"):
        check_plain(deep, "deep")
    arr = np.empty(1, dtype=object)
    arr[0] = x
    np.save(tmp_path / "bomb.npy", arr, allow_pickle=True)
    started = time.monotonic()
    assert read_npy(tmp_path / "bomb.npy", allow_objects=True).shape == (1,)
    assert time.monotonic() - started < 2.0


# -- small but real: modes follow the umask -----------------------------------------------------


def test_files_and_folders_follow_the_umask(tmp_path, trained) -> None:
    old = os.umask(0o022)
    try:
        assert atomic_write_text(tmp_path / "a.txt", "x").stat().st_mode & 0o777 == 0o644
        with atomic_directory(tmp_path / "d") as tmp:
            (tmp / "f").write_text("y")
        assert (tmp_path / "d").stat().st_mode & 0o777 == 0o755
        os.umask(0o077)
        assert atomic_write_text(tmp_path / "b.txt", "x").stat().st_mode & 0o777 == 0o600
    finally:
        os.umask(old)
    run = run_dir(trained, "default", "Pendulum-v1", "sac", 1)
    assert (run / "run.json").stat().st_mode & 0o777 == 0o644  # trained under umask 022
    assert checkpoint_dir(run, 2).stat().st_mode & 0o777 == 0o755
