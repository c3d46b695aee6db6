"""A short SAC run learns Pendulum; task ids train; the CLI reports bad input in one line."""

from __future__ import annotations

import csv

import gymnasium
import numpy as np
import pytest

from motorsynergy.cli import main
from motorsynergy.rl import SACConfig, TrainConfig, train


def _random_return(episodes: int = 3) -> float:
    env = gymnasium.make("Pendulum-v1")
    rng = np.random.default_rng(0)
    total = 0.0
    for i in range(episodes):
        env.reset(seed=i)
        done = False
        while not done:
            _, r, term, trunc, _ = env.step(rng.uniform(-2, 2, 1))
            total += r
            done = term or trunc
    return total / episodes


def test_short_sac_run_beats_random_on_pendulum(tmp_path) -> None:
    cfg = TrainConfig(env_id="Pendulum-v1", algo_config=SACConfig(hidden=(64, 64), actor_lr=1e-3, critic_lr=1e-3,
                                                                  alpha_lr=1e-3),
                      epochs=4, epoch_length=1000, batch_size=128, buffer_size=20_000, warmup_steps=1000,
                      eval_episodes=3, checkpoint_every=10, results=str(tmp_path))
    seen = []
    run = train(cfg, progress_fn=lambda step, m: seen.append((step, m["eval/return_mean"])))[0]
    assert [s for s, _ in seen] == [2000, 3000, 4000, 5000]
    with open(run / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    final = float(rows[-1]["eval/return_mean"])
    random = _random_return()  # about -1200 to -1500
    assert final > random + 600, (final, random)
    assert float(rows[-1]["train/alpha"]) < 1.0  # the temperature has been learnt down from 1


def test_cli_bad_input_is_one_line(capsys, tmp_path) -> None:
    assert main(["train", "--env", "Pendulum-v1", "--env-kwargs", "{bad", "--results", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--env-kwargs" in err[0] and "fix:" in err[0]
    assert main(["train", "--env", "Pendulum-v1", "--algo", "sacc", "--results", str(tmp_path)]) == 2
    assert "did you mean 'sac'" in capsys.readouterr().err


def test_motorsynergy_task_ids_train_and_record_p_and_e(tmp_path) -> None:
    """A task id (made as motorsynergy/<id>) fills analysis_agent and the eval P/E columns from info."""
    import json

    args = ["train", "--env", "HalfCheetah-Energy0-v0", "--algo", "td3", "--epochs", "1", "--epoch-length", "50",
            "--warmup-steps", "50", "--hidden", "8", "8", "--matmul-dtype", "bfloat16", "--eval-episodes", "1",
            "--results", str(tmp_path), "--name", "HC_E0_r1", "--no-progress"]
    assert main(args) == 0
    run = tmp_path / "HC_E0_r1" / "HalfCheetah-Energy0-v0" / "td3" / "seed-1"
    meta = json.loads((run / "run.json").read_text())
    assert (meta["analysis_agent"], meta["name"], meta["status"]) == ("HC", "HC_E0_r1", "complete")
    assert meta["algo_config"]["matmul_dtype"] == "bfloat16" and meta["algo_config"]["hidden"] == [8, 8]
    with open(run / "progress.csv", newline="") as f:
        row = next(csv.DictReader(f))
    # Energy0: reward = forward - 0.1 sum a^2 = ori_reward; energy >= 0 is logged, not penalised
    assert float(row["eval/ori_return_mean"]) == pytest.approx(float(row["eval/return_mean"]), rel=1e-9)
    assert float(row["eval/energy_mean"]) > 0
