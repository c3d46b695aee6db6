"""Lazy package attributes (PEP 562): a package's public names load their module on first use.

Why: importing JAX, MuJoCo or scipy takes seconds, and ``motorsynergy --help`` builds every command's flags
from the config dataclasses, which sit in the same packages. Each package ``__init__`` maps its public names
to their modules and sets ``__getattr__ = lazy_attributes(__name__, WHERE)``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_attributes"]


def lazy_attributes(package: str, where: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` that imports ``package.<where[name]>`` and returns its ``name``."""

    def __getattr__(name: str) -> Any:
        if name in where:
            return getattr(importlib.import_module(f"{package}.{where[name]}"), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
