"""The layers of docs/architecture.md: imports inside the package point one way only.

Parses every module's imports (top level and inside functions) with ``ast`` and checks each
``motorsynergy.<layer>`` it names against the table below, so a new arrow pointing up fails here.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "motorsynergy"

#: layer -> the motorsynergy layers it may import (besides itself).
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "_lazy": set(),  # the lazy package attributes (PEP 562) of the package inits
    "infokeys": set(),
    "threads": set(),  # the commands' BLAS threads: set before numpy loads, so it imports nothing
    "fileio": {"errors"},
    "rundata": {"errors", "fileio", "infokeys"},
    "bodies": {"errors", "fileio"},
    "tasks": {"bodies", "errors", "fileio", "infokeys"},
    # rl makes envs through the tasks layer's one resolver (tasks.make), never a body or a family directly.
    "rl": {"_lazy", "errors", "fileio", "infokeys", "rundata", "tasks"},
    "synergy": {"_lazy", "errors", "fileio", "infokeys", "rundata"},  # numpy/scipy only: no rl, tasks, bodies
    "rollouts": {"_lazy", "errors", "fileio", "infokeys", "rundata", "rl", "tasks"},
    "plots": {"_lazy", "errors", "fileio", "infokeys", "rundata", "synergy"},  # tables in, matplotlib figures out
    "report": {"errors", "fileio", "infokeys", "rundata", "synergy", "plots"},
    "experiments": {"_lazy", "errors", "fileio", "infokeys", "rundata", "rl", "tasks", "bodies", "rollouts",
                    "synergy", "plots", "report", "threads"},
    "cli": {"_lazy", "errors", "fileio", "infokeys", "rundata", "rl", "tasks", "bodies", "rollouts", "synergy",
            "plots", "report", "experiments", "threads"},
    "__init__": {"errors", "tasks"},
    "__main__": {"cli"},
}

#: third-party packages a layer must not import.
FORBIDDEN_EXTERNAL: dict[str, set[str]] = {
    "synergy": {"jax", "flax", "optax", "mujoco", "gymnasium"},
    "threads": {"numpy", "scipy", "jax"},  # it must run before numpy loads its BLAS
    "bodies": {"jax", "flax", "optax"},  # gymnasium only to locate its shipped XML files
    "tasks": {"jax", "flax", "optax"},
    "plots": {"jax", "flax", "optax", "mujoco", "gymnasium"},
    "report": {"jax", "flax", "optax", "mujoco", "gymnasium"},
}


def _layer(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            if node.module == "motorsynergy":
                names.update(f"motorsynergy.{alias.name}" for alias in node.names)
    return names


MODULES = sorted(PACKAGE.rglob("*.py"))


def test_every_layer_is_in_the_table():
    assert {_layer(p) for p in MODULES} <= set(ALLOWED)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_point_down(path: Path):
    layer = _layer(path)
    for name in _imports(path):
        parts = name.split(".")
        if parts[0] == "motorsynergy" and len(parts) > 1:
            target = parts[1]
            if target in ("__version__", "MotorsynergyError", "make"):  # re-exports of the package root
                continue
            assert target == layer or target in ALLOWED[layer], f"{layer} must not import motorsynergy.{target}"
        assert parts[0] not in FORBIDDEN_EXTERNAL.get(layer, set()), f"{layer} must not import {parts[0]}"
