"""TD3 hyper-parameters; the defaults are the reference's (docs/reference.md, 'Training loop', 'TD3')."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rl.common.config import check_field_types, check_hidden, check_matmul_dtype, check_positive

__all__ = ["VARIANTS", "TD3Config", "default_config"]

#: ``"reference"``: the papers' TD3 (actor updated every step, exploration noise inside the actor loss
#: and on the target action); ``"standard"``: Fujimoto et al. 2018 (delayed actor, noise-free actor loss).
VARIANTS = ("reference", "standard")


@dataclass(frozen=True)
class TD3Config:
    """TD3 with twin critics, target policy smoothing and Polyak targets."""

    #: The fields ``--lr`` sets (every optimiser of the algorithm); a class attribute, not a field.
    learning_rates: ClassVar[tuple[str, ...]] = ("actor_lr", "critic_lr")

    hidden: tuple[int, ...] = (256, 256)
    """Hidden widths of the policy and of each Q-network."""
    actor_lr: float = 1e-3
    """Adam learning rate of the policy."""
    critic_lr: float = 1e-3
    """Adam learning rate of the twin Q-networks."""
    adam_eps: float = 1e-7
    """Adam ε (TF/Keras default, as in the reference)."""
    gamma: float = 0.99
    """Discount γ."""
    tau: float = 5e-3
    """Polyak factor of the target networks."""
    target_update_interval: int = 2
    """Gradient steps between target updates (critics and policy targets)."""
    policy_noise: float = 0.2
    """Std of the target-policy smoothing noise."""
    noise_clip: float = 0.5
    """Clip of the smoothing noise."""
    exploration_noise: float = 0.1
    """Std of the Gaussian exploration noise added after tanh."""
    variant: Literal["reference", "standard"] = "reference"
    """``"reference"`` (the papers' quirks, default so that paper runs reproduce) or ``"standard"``."""
    policy_delay: int = 2
    """Standard variant only: critic steps per actor step (the reference variant updates the actor every step)."""
    reward_scale: float = 1.0
    """Multiplier of the reward in the critic target."""
    warmup_steps: int = 10_000
    """Uniform-random env steps before training (reference, TD3)."""
    matmul_dtype: Literal["float32", "bfloat16"] = "float32"
    """Input dtype of the hidden×hidden matrix products: ``"float32"`` (reference) or ``"bfloat16"``
    (float32 accumulation; ≈1.5× faster training on CPUs with AMX, docs/training.md)."""

    def __post_init__(self) -> None:
        where = "TD3 config"
        check_field_types(self, where, "--algo-config.")
        object.__setattr__(self, "hidden", check_hidden(where, self.hidden))
        check_matmul_dtype(where, self.matmul_dtype)
        if self.variant not in VARIANTS:
            raise MotorsynergyError(f"variant must be one of {VARIANTS}, got {self.variant!r}", where=where,
                                    fix="--algo-config.variant reference or standard")
        check_positive(where, "--algo-config.",
                       actor_lr=self.actor_lr, critic_lr=self.critic_lr, adam_eps=self.adam_eps,
                       tau=self.tau, target_update_interval=self.target_update_interval,
                       policy_delay=self.policy_delay)
        if min(self.policy_noise, self.noise_clip, self.exploration_noise) < 0 or not 0 <= self.gamma <= 1:
            raise MotorsynergyError("noise scales must be >= 0 and 0 <= gamma <= 1", where=where)
        if self.warmup_steps < 0:
            raise MotorsynergyError(f"warmup_steps must be >= 0, got {self.warmup_steps}", where=where)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> TD3Config:
        """Rebuild from the JSON form stored in ``run.json`` and checkpoints."""
        return cls(**values)


def default_config(**overrides: Any) -> TD3Config:
    """A fresh :class:`TD3Config` with the reference defaults, changed by ``overrides``."""
    return TD3Config(**overrides)
