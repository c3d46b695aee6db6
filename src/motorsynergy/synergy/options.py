"""The options of the synergy tool as data (a light module: no numpy), so that ``motorsynergy synergy``
generates its flags from them like every other command (docs/synergy.md, 'Non-negative synergies',
'How many synergies')."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from motorsynergy.errors import MotorsynergyError

__all__ = ["CountThresholds", "NMFOptions"]


@dataclass(frozen=True)
class NMFOptions:
    """How the non-negative factorisations are fitted (:func:`motorsynergy.synergy.nmf.nmf`, one per k)."""

    split: bool = False
    """Split every channel into its positive and negative parts first, for signed data such as joint actions."""
    restarts: int = 10
    """Random restarts per k; the best fit (lowest residual) is kept."""
    seed: int = 0
    """Seed of the restarts."""
    tol: float = 1e-4
    """Convergence tolerance: the relative change of the residual between iterations."""
    max_iter: int = 500
    """Iteration cap per fit."""

    def __post_init__(self) -> None:
        if int(self.restarts) < 1 or int(self.max_iter) < 1 or not float(self.tol) > 0:
            raise MotorsynergyError(
                f"restarts and max_iter must be >= 1 and tol > 0, got {self.restarts}, {self.max_iter}, "
                f"{self.tol}",
                where="NMF options", fix="e.g. --restarts 10 --max-iter 500 --tol 1e-4")

    def as_kwargs(self) -> dict[str, Any]:
        """The keywords of :func:`motorsynergy.synergy.decompose.spatial_synergy`."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class CountThresholds:
    """The criteria of 'how many synergies' (:func:`motorsynergy.synergy.criteria.synergy_count`)."""

    vaf_threshold: float = 0.90
    """The smallest k with VAF >= this."""
    channel_threshold: float = 0.75
    """The same with every channel's own VAF >= this too."""

    def __post_init__(self) -> None:
        for name in ("vaf_threshold", "channel_threshold"):
            if not 0.0 < float(getattr(self, name)) <= 1.0:
                raise MotorsynergyError(f"{name} must lie in (0, 1], got {getattr(self, name)}",
                                        where=f"--{name.replace('_', '-')}", fix="e.g. 0.9")
