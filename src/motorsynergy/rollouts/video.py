"""Videos of a trained policy: ``motorsynergy play`` (the reference's ``simulate_policy``, headless, saved).

The reference looked at a checkpoint in an on-screen viewer and saved nothing. Here a
checkpoint's deterministic policy (:func:`motorsynergy.rl.load_policy`) is run on the env
of its ``run.json``, every step is rendered by :class:`motorsynergy.tasks.camera.Framer`
(a camera that frames the body, a floor and wall where the body has none) and streamed
into an MP4 or GIF (:class:`motorsynergy.tasks.media.VideoWriter`).

Episode ``i`` starts from the reset seed that ``motorsynergy collect`` recorded for it in
``rollouts/<epoch>.npz`` (or, before a collection, the default seeds of
:class:`motorsynergy.rollouts.CollectConfig`), so the video shows the episodes that were analysed.
Each episode gives ``steps + 1`` frames (the reset state, then one frame per step) at the env's
real-time rate (``1 / dt`` frames per second).

Default output: ``<run>/videos/<epoch:06d>.mp4`` (``.gif`` when no MP4 encoder is installed),
where the experiment report looks for it. :func:`play_headless` runs :func:`play` in a child
process with EGL, then OSMesa (:func:`motorsynergy.tasks.render.run_headless`); everything that
can be checked without rendering is checked first, in this process, by :func:`plan_play`.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import read_json
from motorsynergy.rollouts.collect import CollectConfig
from motorsynergy.rollouts.config import PlayConfig
from motorsynergy.rundata import rollout_path

__all__ = ["PlayConfig", "PlayPlan", "PlayResult", "default_video_path", "plan_play", "play", "play_headless"]


@dataclass(frozen=True)
class PlayPlan:
    """A checked request: which checkpoint, which env, which file."""

    run_dir: Path
    checkpoint: Path
    epoch: int
    env_id: str
    env_kwargs: dict[str, Any]
    output: Path
    config: PlayConfig
    reset_seeds: tuple[int, ...]
    """one per episode."""


@dataclass(frozen=True)
class PlayResult:
    """What was written."""

    path: Path
    epoch: int
    frames: int
    fps: float
    returns: tuple[float, ...]
    """sum of the env's rewards in each episode."""


def default_video_path(run_dir: str | os.PathLike[str], epoch: int) -> Path:
    """``<run>/videos/<epoch:06d>.mp4``, or ``.gif`` when MP4 cannot be written here."""
    from motorsynergy.tasks.media import mp4_available

    return Path(run_dir) / "videos" / f"{int(epoch):06d}{'.mp4' if mp4_available() else '.gif'}"


def _split_run(path: Path) -> tuple[Path, int | None]:
    """A checkpoint folder ``<run>/checkpoints/<epoch>`` is accepted for RUN too: (run, epoch)."""
    if path.parent.name == "checkpoints" and path.name.isdigit() and (path / "meta.json").is_file():
        return path.parents[1], int(path.name)
    return path, None


def _reset_seeds(run_dir: Path, epoch: int, config: PlayConfig) -> tuple[int, ...]:
    """Seeds of the episodes: ``config.seed + i``, else the collection's (recorded, else default)."""
    n = int(config.episodes)
    if config.seed is not None:
        return tuple(int(config.seed) + i for i in range(n))
    recorded = np.zeros(0, np.int64)
    path = rollout_path(run_dir, epoch)
    if path.is_file():
        try:
            with np.load(path, allow_pickle=False) as arrays:
                recorded = np.asarray(arrays["reset_seeds"], np.int64) if "reset_seeds" in arrays else recorded
        except (OSError, ValueError):  # a damaged file is the collection's business; play uses the defaults
            recorded = np.zeros(0, np.int64)
    recorded = recorded[recorded >= 0]  # -1: unknown (imported data)
    if recorded.size == 0:
        recorded = np.array([CollectConfig().seed], np.int64)
    seeds = [int(s) for s in recorded[:n]]
    seeds += [int(recorded[-1]) + 1 + k for k in range(n - len(seeds))]  # more episodes than were collected
    return tuple(seeds)


def plan_play(run: str | os.PathLike[str], output: str | os.PathLike[str] | None = None,
              config: PlayConfig | None = None) -> PlayPlan:
    """Check everything that needs no rendering: the run, the checkpoint, the output file."""
    from motorsynergy.rl import list_checkpoints
    from motorsynergy.tasks.media import check_video_path

    config = config or PlayConfig()
    run_dir, epoch_in_path = _split_run(Path(run))
    if not (run_dir / "run.json").is_file():
        raise MotorsynergyError(
            "not a run folder (no run.json)", where=str(run_dir),
            fix="pass a run folder results/<experiment>/<env-id>/<algo>/seed-<k> (or one of its checkpoints)",
        )
    meta = read_json(run_dir / "run.json")
    checkpoints = dict(list_checkpoints(run_dir))
    if not checkpoints:
        raise MotorsynergyError("the run has no complete checkpoint", where=str(run_dir / "checkpoints"),
                                fix="train it first (motorsynergy train), or resume it until it saves one")
    epoch = config.epoch if config.epoch is not None else epoch_in_path
    if epoch is None:
        epoch = max(checkpoints)
    if epoch_in_path is not None and config.epoch is not None and config.epoch != epoch_in_path:
        raise MotorsynergyError(f"--checkpoint {config.epoch} contradicts the checkpoint folder {epoch_in_path}",
                                where=str(run), fix="give the run folder with --checkpoint, or the folder alone")
    if epoch not in checkpoints:
        shown = sorted(checkpoints)
        listing = ", ".join(map(str, shown)) if len(shown) <= 12 else f"{shown[0]} … {shown[-1]} ({len(shown)})"
        raise MotorsynergyError(f"no checkpoint of epoch {epoch}", where=str(run_dir),
                                fix=f"use one of the saved epochs: {listing}")
    env_id = meta.get("env_id")
    if not isinstance(env_id, str):
        raise MotorsynergyError("run.json has no env_id", where=str(run_dir / "run.json"),
                                fix="re-create the run with motorsynergy train")
    target = Path(output) if output is not None else default_video_path(run_dir, epoch)
    check_video_path(target, width=config.width, height=config.height)
    return PlayPlan(run_dir=run_dir, checkpoint=checkpoints[epoch], epoch=int(epoch), env_id=env_id,
                    env_kwargs=dict(meta.get("env_kwargs") or {}), output=target, config=config,
                    reset_seeds=_reset_seeds(run_dir, int(epoch), config))


def play(plan: PlayPlan, *, log: Any = None) -> PlayResult:
    """Render the plan's episodes into its output file with the OpenGL backend of this process."""
    from motorsynergy.rl import load_policy
    from motorsynergy.rollouts.envs import make_env
    from motorsynergy.tasks.camera import Framer, default_view
    from motorsynergy.tasks.media import VideoWriter

    cfg = plan.config
    policy = load_policy(plan.checkpoint)
    env = make_env(plan.env_id, plan.env_kwargs)
    try:
        base = env.unwrapped
        if not hasattr(base, "model") or not hasattr(base, "data"):
            raise MotorsynergyError(f"{plan.env_id} is not a MuJoCo env (no model to render)",
                                    where=str(plan.run_dir))
        body = getattr(getattr(base, "task_info", None), "body", None)
        fps = float(env.metadata.get("render_fps") or round(1.0 / float(getattr(base, "dt", 0.05))))
        returns = []
        started = time.monotonic()
        total_frames = cfg.episodes * (cfg.steps + 1)  # at most: an episode may end early
        every = max(1, total_frames // 10)  # a line each tenth: rendering 1 000 frames takes minutes
        with Framer(base.model, view=cfg.camera or default_view(body), body=body, width=cfg.width,
                    height=cfg.height) as framer, VideoWriter(plan.output, fps=fps) as video:
            for episode in range(cfg.episodes):
                obs, _ = env.reset(seed=plan.reset_seeds[episode])
                framer.reframe(base.data)
                video.append(framer.render(base.data))
                total, steps = 0.0, 0
                for _ in range(cfg.steps):
                    action = policy.env_action(np.asarray(policy.act(np.asarray(obs, np.float32)[None])))[0]
                    obs, reward, terminated, truncated, _ = env.step(action)
                    total += float(reward)
                    steps += 1
                    video.append(framer.render(base.data))
                    if log is not None and video.frames % every == 0:
                        _progress_line(log, video.frames, total_frames, time.monotonic() - started)
                    if terminated or truncated:
                        break
                returns.append(total)
                if log is not None:
                    print(f"episode {episode + 1}/{cfg.episodes}: {steps} steps, return {total:.2f}", file=log,
                          flush=True)
            frames = video.frames
    finally:
        env.close()
    return PlayResult(path=plan.output, epoch=plan.epoch, frames=frames, fps=fps, returns=tuple(returns))


def _progress_line(log: Any, done: int, total: int, seconds: float) -> None:
    """``frame 200/1000 (20 %), 48 s, about 3 min 12 s left`` (the total is the most frames the plan can have)."""
    left = seconds / done * (total - done) if done else 0.0
    minutes, rest = divmod(round(left), 60)
    eta = f"{minutes} min {rest:02d} s" if minutes else f"{rest} s"
    print(f"frame {done}/{total} ({100 * done // total} %), {seconds:.0f} s, about {eta} left",
          file=log, flush=True)


def play_headless(plan: PlayPlan, *, timeout: float | None = None) -> str:
    """:func:`play` in a child process, EGL first, then OSMesa; returns the backend that rendered."""
    from motorsynergy.tasks.render import run_headless

    payload = {"run_dir": str(plan.run_dir), "epoch": plan.epoch, "output": str(plan.output),
               "config": asdict(plan.config) | {"epoch": plan.epoch}}  # same seeds: plan_play runs again
    return run_headless("motorsynergy.rollouts.video", payload, timeout=timeout, where=str(plan.output))


def _job(payload: dict[str, Any]) -> None:
    plan = plan_play(payload["run_dir"], payload["output"], PlayConfig(**payload["config"]))
    play(plan, log=sys.stdout)


if __name__ == "__main__":
    from motorsynergy.tasks.render import headless_main

    sys.exit(headless_main(_job, sys.argv[1:]))
