"""``motorsynergy play``: a checkpoint's policy rendered into a video, and its bad inputs.

One tiny run (the 2-joint arm, one epoch of 5 steps) is trained for the module. The video's
frame count and size are read back, and its episode returns are checked against
:func:`motorsynergy.rollouts.collect_policy` on the same seeds (the video shows the episodes
that the collection analyses).
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from motorsynergy.cli import main
from motorsynergy.errors import MotorsynergyError
from motorsynergy.rl import SACConfig, TrainConfig, load_policy, train
from motorsynergy.rollouts import CollectConfig, collect_policy
from motorsynergy.rollouts.video import PlayConfig, plan_play, play

ENV = "VA-Energy0-v0"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("play")
    (path,) = train(TrainConfig(env_id=ENV, algo_config=SACConfig(hidden=(8,)), seeds=(0,), epochs=1,
                                epoch_length=5, warmup_steps=5, batch_size=4, buffer_size=50, eval_episodes=0,
                                checkpoint_every=1, results=str(root)))
    return path


def _read(path):
    import imageio.v3 as iio

    return iio.imread(path, index=None, **({"plugin": "FFMPEG"} if path.suffix == ".mp4" else {}))


def test_play_writes_the_collected_episodes(run):
    from motorsynergy.rundata import rollout_path, save_rollouts

    rollouts = collect_policy(load_policy(run / "checkpoints" / "000001"), ENV, None,
                              CollectConfig(n_episodes=2, n_steps=3, seed=11))
    save_rollouts(rollout_path(run, 1), rollouts)  # what `collect` would write
    config = PlayConfig(episodes=2, steps=3, width=32, height=24)
    plan = plan_play(run, None, config)
    assert plan.reset_seeds == (11, 12)  # the recorded seeds
    assert plan_play(run, None, PlayConfig(episodes=3)).reset_seeds == (11, 12, 13)
    assert plan_play(run, None, PlayConfig(seed=5, episodes=2)).reset_seeds == (5, 6)
    assert plan.output == run / "videos" / "000001.mp4" and plan.epoch == 1
    import io

    log = io.StringIO()
    result = play(plan, log=log)
    lines = [line for line in log.getvalue().splitlines() if line.startswith("frame ")]
    assert lines and lines[-1].startswith("frame 8/8 (100 %)")  # progress while rendering, not only at the end
    frames = _read(result.path)
    assert result.frames == 2 * (3 + 1) and frames.shape == (8, 24, 32, 3)
    from motorsynergy.tasks import make

    assert result.fps == round(1.0 / make(ENV).unwrapped.dt)  # real time: one frame per env step
    reward = rollouts.info["reward"] if "reward" in rollouts.info else rollouts.info["ori_reward"]
    np.testing.assert_allclose(result.returns, reward.sum(axis=1), rtol=1e-6)


def test_play_command_renders_headless_into_a_gif(run, tmp_path, capfd):
    out = tmp_path / "clip.gif"
    code = main(["play", str(run / "checkpoints" / "000001"), "--steps", "2", "--width", "32", "--height", "32",
                 "--camera", "three-quarter", "-o", str(out)])
    assert code == 0, capfd.readouterr().err
    assert _read(out).shape[1:] == (32, 32, 3)
    printed = capfd.readouterr().out
    assert "episode 1/1: 2 steps" in printed and f"wrote {out}" in printed


def test_without_a_collection_the_default_seeds_are_used(tmp_path):
    from motorsynergy.rollouts.video import _reset_seeds

    assert _reset_seeds(tmp_path, 1, PlayConfig(episodes=2)) == (CollectConfig().seed, CollectConfig().seed + 1)


def test_bad_inputs_are_clear_errors(run, tmp_path):
    with pytest.raises(MotorsynergyError, match=r"no run\.json"):
        plan_play(tmp_path)
    empty = tmp_path / "empty"
    empty.mkdir()
    shutil.copy(run / "run.json", empty / "run.json")
    with pytest.raises(MotorsynergyError, match=r"no complete checkpoint.*motorsynergy train"):
        plan_play(empty)
    with pytest.raises(MotorsynergyError, match=r"no checkpoint of epoch 7.*saved epochs: 1"):
        plan_play(run, None, PlayConfig(epoch=7))
    with pytest.raises(MotorsynergyError, match="unknown camera 'fisheye'"):
        PlayConfig(camera="fisheye")
    (tmp_path / "file").write_text("x")
    with pytest.raises(MotorsynergyError, match="cannot write into"):
        plan_play(run, tmp_path / "file" / "v.mp4")
    with pytest.raises(MotorsynergyError, match="episodes must be >= 1"):
        PlayConfig(episodes=0)
    assert main(["play", str(run), "--checkpoint", "3", "-o", str(tmp_path / "v.gif")]) == 2


def test_without_an_mp4_encoder_videos_are_gifs(run, monkeypatch):
    import motorsynergy.tasks.media as media

    monkeypatch.setattr(media, "mp4_available", lambda: False)
    assert plan_play(run).output.name == "000001.gif"
    with pytest.raises(MotorsynergyError, match="imageio-ffmpeg"):
        plan_play(run, run / "x.mp4")
