"""Suite-wide settings: one XLA compilation cache for the whole test session.

Most of a tiny training run's time is XLA compiling its update step (about 20 s on a busy CI core for an
8-unit SAC on Pendulum), and every ``train`` call builds fresh jitted closures, so JAX's in-memory cache never
hits across calls. JAX's persistent compilation cache is keyed by the lowered program (shapes,
constants, flags, jax version), not by the Python function: a later run with the same shapes and
hyperparameters loads the executable compiled by an earlier one instead of compiling it again. A loaded
executable is the same machine code, so every number is unchanged (tests/experiments/test_pinned_numbers.py
checks that its digits stay identical). The cache lives in a fresh temporary folder per session, so a run of
the suite never depends on a previous one; set ``JAX_COMPILATION_CACHE_DIR`` to keep one across sessions
instead. ``XDG_CACHE_HOME`` points at a fresh folder too, so that the suite neither reads nor writes the
user's cached speeds (``plan``), job ratios and finish times (``reproduce``).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

_SESSION_CACHE: str | None = None


def pytest_configure(config) -> None:
    """Point JAX (this process and the ``python -m motorsynergy`` subprocesses that tests start) at the cache."""
    global _SESSION_CACHE
    if not os.environ.get("JAX_COMPILATION_CACHE_DIR"):
        _SESSION_CACHE = tempfile.mkdtemp(prefix="motorsynergy-xla-cache-")
        os.environ["JAX_COMPILATION_CACHE_DIR"] = _SESSION_CACHE
    os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")  # tiny networks compile often
    if not os.environ.get("MOTORSYNERGY_TESTS_OWN_CACHE"):  # speeds, job ratios, finish times: not the user's
        os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="motorsynergy-test-cache-")
        os.environ["MOTORSYNERGY_TESTS_OWN_CACHE"] = "1"
    import jax

    jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])
    jax.config.update("jax_persistent_cache_min_compile_time_secs",
                      float(os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"]))


#: Test modules that train agents, run whole pipelines or start commands in subprocesses: ``make test``
#: runs them, ``make test-fast`` (``-m "not slow"``, the tier for a quick check while editing) leaves them out.
SLOW_MODULES = frozenset({
    "experiments/test_pipeline.py", "experiments/test_demo.py", "experiments/test_reproduce.py",
    "experiments/test_ray.py", "experiments/test_config.py", "experiments/test_live_synergy.py",
    "experiments/test_pinned_numbers.py", "experiments/test_parallel_collect.py",
    "experiments/test_follow_collect.py", "rl/test_resume.py", "rl/test_training.py", "rl/test_checkpoint.py",
    "rl/test_updates_per_call.py", "rl/test_bf16.py", "rl/test_losses.py", "rollouts/test_play.py",
    "test_reliability.py",
    "tasks/test_envs_all.py",
})


def pytest_collection_modifyitems(config, items) -> None:
    """Mark the items of :data:`SLOW_MODULES` ``slow``."""
    import pytest

    root = Path(__file__).parent
    for item in items:
        path = Path(str(item.fspath))
        if path.is_relative_to(root) and path.relative_to(root).as_posix() in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)


def pytest_unconfigure(config) -> None:
    if _SESSION_CACHE is not None:
        shutil.rmtree(_SESSION_CACHE, ignore_errors=True)
        os.environ.pop("JAX_COMPILATION_CACHE_DIR", None)
