"""motorsynergy: how motor synergies emerge when deep-RL agents learn to move a body.

The package is layered (see ``docs/architecture.md``); arrows point one way::

    bodies -> tasks -> rl -> rollouts -> synergy -> plots/report -> experiments -> cli

``motorsynergy.synergy`` needs only numpy/scipy and can be used on any
(episodes x time x joints) array. ``motorsynergy.make`` builds a registered
environment (it imports the simulation layer lazily, so ``import motorsynergy``
stays cheap).
"""

from __future__ import annotations

from importlib import metadata as _metadata
from typing import Any

from motorsynergy.errors import MotorsynergyError

try:
    __version__ = _metadata.version("motorsynergy")
except _metadata.PackageNotFoundError:  # running from a source tree without an install
    __version__ = "0.0.0+source"

__all__ = ["MotorsynergyError", "__version__", "make"]


def make(env_id: str, **kwargs: Any):
    """Build a registered motorsynergy environment (lazy import of ``motorsynergy.tasks``)."""
    from motorsynergy.tasks import make as _make

    return _make(env_id, **kwargs)
