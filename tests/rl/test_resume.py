"""Resume after SIGKILL is bit-exact; seeds in one process equal their single-seed runs; Ctrl-C checkpoints."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from learner_helpers import checkpoint_learner, same_learner
from motorsynergy.cli import main
from motorsynergy.rl import SACConfig, TrainConfig, Trainer, list_checkpoints, train
from motorsynergy.rundata import checkpoint_dir, run_dir

SRC = Path(__file__).resolve().parents[2] / "src"
# epochs of 150 steps end Pendulum's 200-step episodes early: the forced episode end at each epoch is covered
ARGS = ["train", "--env", "Pendulum-v1", "--algo", "sac", "--epochs", "6", "--epoch-length", "150",
        "--checkpoint-every", "2", "--hidden", "16", "16", "--batch-size", "32", "--buffer-size", "5000",
        "--warmup-steps", "200", "--eval-episodes", "1", "--save-buffer", "--no-progress"]


def _learner(results: Path, seed: int, epoch: int = 6) -> dict[str, np.ndarray]:
    return checkpoint_learner(results, seed, epoch)


def _start(results: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(SRC), "XLA_FLAGS": os.environ.get("XLA_FLAGS", "")}
    return subprocess.Popen([sys.executable, "-m", "motorsynergy", *ARGS, "--results", str(results), *extra],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


def _wait_for(proc: subprocess.Popen, path: Path, timeout: float = 120.0) -> None:
    t0 = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.stdout.read().decode()
        assert time.monotonic() - t0 < timeout, "no checkpoint appeared"
        time.sleep(0.005)


def test_sigkill_resume_is_bit_exact_and_seeds_equal_single_runs(tmp_path) -> None:
    # uninterrupted: seeds 1 and 2 in one process
    assert main([*ARGS, "--seeds", "1", "2", "--results", str(tmp_path / "full")]) == 0
    # seed 2 alone, killed with SIGKILL after its second checkpoint, then resumed
    proc = _start(tmp_path / "killed", "--seed", "2")
    run = run_dir(tmp_path / "killed", "default", "Pendulum-v1", "sac", 2)
    _wait_for(proc, checkpoint_dir(run, 2))
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = [e for e, _ in list_checkpoints(run)]
    assert done and done[-1] < 6, f"the kill came too late to test anything: {done}"
    assert main([*ARGS, "--seed", "2", "--resume", "--results", str(tmp_path / "killed")]) == 0
    assert same_learner(_learner(tmp_path / "killed", 2), _learner(tmp_path / "full", 2))
    assert not same_learner(_learner(tmp_path / "full", 1), _learner(tmp_path / "full", 2))
    rows = (run / "progress.csv").read_text().splitlines()
    assert [int(r.split(",")[0]) for r in rows[1:]] == list(range(1, 7))


def test_vmapped_seeds_match_single_seed_runs_closely(tmp_path) -> None:
    """``seed_batching="vmap"``: one vmapped compile; equal to the single-seed run up to float rounding."""
    base = dict(env_id="Pendulum-v1", algo_config=SACConfig(hidden=(16,)), epochs=1, epoch_length=100,
                warmup_steps=50, batch_size=32, buffer_size=500, eval_episodes=0, checkpoint_every=1)
    vmapped = Trainer(TrainConfig(**base, seeds=(4, 5), seed_batching="vmap", results=str(tmp_path / "v")))
    vmapped.run()
    assert vmapped.vmapped and vmapped.step_fn._cache_size() == 1  # one compile for both seeds
    train(TrainConfig(**base, seeds=(5,), seed_batching="loop", results=str(tmp_path / "s")))

    v, s = checkpoint_learner(tmp_path / "v", 5, 1), checkpoint_learner(tmp_path / "s", 5, 1)
    for k in v:
        np.testing.assert_allclose(v[k], s[k], rtol=1e-3, atol=1e-4, err_msg=k)


def test_run_json_says_per_command_whether_the_seeds_were_vmapped(tmp_path) -> None:
    """A resume may switch ``seed_batching`` (it rounds differently, it is not the run's definition): each
    history entry says how that command trained, the top level how the latest one did."""
    base = dict(env_id="Pendulum-v1", algo_config=SACConfig(hidden=(8,)), epoch_length=60, warmup_steps=30,
                batch_size=16, buffer_size=200, eval_episodes=0, checkpoint_every=1, seeds=(1, 2),
                results=str(tmp_path))
    train(TrainConfig(**base, epochs=1, seed_batching="vmap"))
    train(TrainConfig(**base, epochs=2, seed_batching="loop", resume=True))
    for seed in (1, 2):
        meta = json.loads((run_dir(tmp_path, "default", "Pendulum-v1", "sac", seed) / "run.json").read_text())
        assert [(h["event"], h["seeds_vmapped"]) for h in meta["history"]] == [("start", True), ("resume", False)]
        assert meta["seeds_vmapped"] is False and meta["seeds_in_process"] == [1, 2]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_writes_resumable_checkpoint(tmp_path, signum) -> None:
    proc = _start(tmp_path, "--seed", "1", "--checkpoint-every", "100")
    run = run_dir(tmp_path, "default", "Pendulum-v1", "sac", 1)
    _wait_for(proc, run / "progress.csv")
    proc.send_signal(signum)
    out = proc.communicate(timeout=120)[0].decode()
    assert proc.returncode == 130, out
    done = [e for e, _ in list_checkpoints(run)]
    assert len(done) == 1 and done[0] < 6, out
    assert main([*ARGS, "--seed", "1", "--checkpoint-every", "100", "--resume", "--results", str(tmp_path)]) == 0
    assert [e for e, _ in list_checkpoints(run)] == [done[0], 6]
