"""How checkpoints are rolled out (episodes, length, reset seeds) and played into videos: the configs of
``collect`` and ``play``, whose flags are generated from them (a light module: no JAX, no MuJoCo)."""

from __future__ import annotations

from dataclasses import dataclass

from motorsynergy.errors import MotorsynergyError

__all__ = ["CollectConfig", "PlayConfig"]


@dataclass(frozen=True)
class CollectConfig:
    """How many rollouts of which length, from which reset seeds (docs/reference.md, 'Rollout collection':
    10 × 1000)."""

    n_episodes: int = 10
    """rollouts per checkpoint (the reference always used 10; the spatiotemporal analysis uses 9 components)."""
    n_steps: int = 1000
    """maximum steps per rollout; an episode that terminates or is truncated earlier is shorter."""
    seed: int = 1_000_000
    """episode ``i`` is reset with seed ``seed + i`` (kept apart from the small seeds training uses)."""

    def __post_init__(self) -> None:
        if int(self.n_episodes) < 1:
            raise MotorsynergyError(
                f"n_episodes must be >= 1, got {self.n_episodes}", where="CollectConfig.n_episodes",
                fix="collect at least one episode (the papers used 10)",
            )
        if int(self.n_steps) < 1:
            raise MotorsynergyError(
                f"n_steps must be >= 1, got {self.n_steps}", where="CollectConfig.n_steps",
                fix="use the episode length of the task (1000 for the paper envs)",
            )
        if not 0 <= int(self.seed) <= 2**32 - 1 - int(self.n_episodes):
            raise MotorsynergyError(
                f"seed must lie in [0, 2**32 - 1 - n_episodes], got {self.seed}", where="CollectConfig.seed",
                fix="pick a non-negative seed below 4e9",
            )

    def as_dict(self) -> dict[str, int]:
        return {"n_episodes": int(self.n_episodes), "n_steps": int(self.n_steps), "seed": int(self.seed)}


@dataclass(frozen=True)
class PlayConfig:
    """What to record (``motorsynergy play`` options)."""

    epoch: int | None = None
    """checkpoint epoch to play; None: the last complete checkpoint."""
    episodes: int = 1
    """episodes recorded one after the other into the same video."""
    steps: int = 1000
    """steps per episode at most (paper episodes last 1000 steps); an episode that ends stops earlier."""
    camera: str | None = None
    """one of :data:`motorsynergy.tasks.camera.VIEWS`; None: the body's tracking view."""
    width: int = 480
    """video width in pixels."""
    height: int = 480
    """video height in pixels."""
    seed: int | None = None
    """episode ``i`` is reset with ``seed + i``; None: the seeds of the checkpoint's rollout file, if any,
    else those of :class:`~motorsynergy.rollouts.CollectConfig` (``1000000 + i``)."""

    def __post_init__(self) -> None:
        for name in ("episodes", "steps", "width", "height"):
            value = getattr(self, name)
            if int(value) < 1:
                raise MotorsynergyError(f"{name} must be >= 1, got {value}", where=f"--{name}")
        if self.camera is not None:
            from motorsynergy.tasks.camera import check_view

            check_view(self.camera)
