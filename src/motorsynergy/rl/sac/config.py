"""SAC hyper-parameters; the defaults are the reference's (docs/reference.md, 'Training loop', 'SAC')."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rl.common.config import check_field_types, check_hidden, check_matmul_dtype, check_positive

__all__ = ["SACConfig", "default_config"]


@dataclass(frozen=True)
class SACConfig:
    """Soft Actor-Critic with twin critics and a learned temperature α."""

    #: The fields ``--lr`` sets (every optimiser of the algorithm); a class attribute, not a field.
    learning_rates: ClassVar[tuple[str, ...]] = ("actor_lr", "critic_lr", "alpha_lr")

    hidden: tuple[int, ...] = (256, 256)
    """Hidden widths of the policy and of each Q-network (reference: 256, 2 layers)."""
    actor_lr: float = 3e-4
    """Adam learning rate of the policy."""
    critic_lr: float = 3e-4
    """Adam learning rate of the twin Q-networks."""
    alpha_lr: float = 3e-4
    """Adam learning rate of log α."""
    adam_eps: float = 1e-7
    """Adam ε; the reference used TF/Keras Adam, whose default is 1e-7 (optax's is 1e-8)."""
    gamma: float = 0.99
    """Discount γ."""
    tau: float = 5e-3
    """Polyak factor of the target critics: θ̄ ← τθ + (1 − τ)θ̄."""
    target_update_interval: int = 1
    """Gradient steps between target updates."""
    reward_scale: float = 1.0
    """Multiplier of the reward in the critic target."""
    target_entropy: float | None = None
    """Entropy target H̄ of the α loss; ``None`` means −|A| (the reference's ``'auto'``)."""
    initial_alpha: float = 1.0
    """Initial temperature α = exp(log α) (reference: log α = 0)."""
    std_min: float = 1e-5
    """The reference policy's std is ``softplus(x) + std_min`` (not a clipped exp of log-std,
    docs/reference.md, 'SAC')."""
    log_prob_epsilon: float = 1e-6
    """ε in the tanh correction log(1 − tanh(u)² + ε) of the reference policy."""
    warmup_steps: int = 1000
    """Uniform-random env steps before training (reference n_initial_exploration_steps for SAC)."""
    matmul_dtype: Literal["float32", "bfloat16"] = "float32"
    """Input dtype of the hidden×hidden matrix products: ``"float32"`` (reference) or ``"bfloat16"``
    (float32 accumulation; 1.3–1.6× faster training on CPUs with AMX, docs/training.md)."""

    def __post_init__(self) -> None:
        where = "SAC config"
        check_field_types(self, where, "--algo-config.")
        object.__setattr__(self, "hidden", check_hidden(where, self.hidden))
        check_matmul_dtype(where, self.matmul_dtype)
        check_positive(where, "--algo-config.",
                       actor_lr=self.actor_lr, critic_lr=self.critic_lr, alpha_lr=self.alpha_lr,
                       adam_eps=self.adam_eps, tau=self.tau, initial_alpha=self.initial_alpha,
                       target_update_interval=self.target_update_interval, std_min=self.std_min)
        if not 0 <= self.gamma <= 1 or not self.tau <= 1:
            raise MotorsynergyError(f"need 0 <= gamma <= 1 and 0 < tau <= 1, got {self.gamma}, {self.tau}",
                                    where=where)
        if self.warmup_steps < 0:
            raise MotorsynergyError(f"warmup_steps must be >= 0, got {self.warmup_steps}", where=where)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> SACConfig:
        """Rebuild from the JSON form stored in ``run.json`` and checkpoints."""
        return cls(**values)


def default_config(**overrides: Any) -> SACConfig:
    """A fresh :class:`SACConfig` with the reference defaults, changed by ``overrides``."""
    return SACConfig(**overrides)
