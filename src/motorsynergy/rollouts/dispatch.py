"""Synchronous JAX dispatch for processes that only evaluate policies.

Why: with JAX's default asynchronous CPU dispatch, each call hands the computation to a
worker thread and the caller waits for it. Collection calls the policy once per step and
needs the answer at once, so there is nothing to overlap, and on a busy machine the
hand-off's wake-up latency dominates: measured here, a (10, 17) -> (10, 6) 256x256 policy
call interleaved with env steps took about 1.0-1.9 ms with async dispatch and 0.34-0.57 ms
with synchronous dispatch (2-core machine under load, XLA single-threaded). The setting is
read when JAX's CPU backend starts, so it must be made before the first JAX computation;
the ``collect`` command does it first thing. Results are bit-identical either way.
"""

from __future__ import annotations

import os
import sys

__all__ = ["XLA_SINGLE_THREAD", "compilation_cache_dir", "prefer_single_threaded_xla", "prefer_sync_dispatch",
           "use_compilation_cache"]

#: One single-threaded XLA process per core is fastest for these small networks (ecosystem measurements).
XLA_SINGLE_THREAD = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"


def prefer_single_threaded_xla() -> None:
    """Set ``XLA_FLAGS`` to single-threaded XLA unless the user set it or JAX is already imported."""
    if "jax" not in sys.modules:
        os.environ.setdefault("XLA_FLAGS", XLA_SINGLE_THREAD)


def prefer_sync_dispatch() -> None:
    """Ask JAX for synchronous CPU dispatch (no effect once the CPU backend has started)."""
    import jax

    jax.config.update("jax_cpu_enable_async_dispatch", False)


def compilation_cache_dir() -> str:
    """Where compiled XLA programs are kept between processes: ``$JAX_COMPILATION_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/motorsynergy/xla`` (``~/.cache/motorsynergy/xla``)."""
    if os.environ.get("JAX_COMPILATION_CACHE_DIR"):
        return os.environ["JAX_COMPILATION_CACHE_DIR"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "motorsynergy", "xla")


def use_compilation_cache() -> None:
    """Keep compiled programs on disk, so that the jobs of a plan (same shapes, new processes) compile once.

    Every job process of ``reproduce`` compiles the same SAC step, policy and evaluation functions; from
    the cache the later jobs load them instead (docs/benchmarks.md, 'Start-up'). Every program is stored,
    however fast it compiles (``JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS`` = 0 unless set): the eager
    initialisation of a learner compiles about 50 tiny programs of 20-30 ms each, which JAX's default
    threshold would never store, and loading them instead saves about 2 s of every job's start (the
    cache grows by about 0.2 MB per learner shape). Set ``JAX_COMPILATION_CACHE_DIR`` to keep it elsewhere.
    """
    directory = compilation_cache_dir()
    seconds = os.environ.get("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
    if "jax" not in sys.modules:  # read by JAX when it is imported (and by the processes this one starts)
        os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", directory)
        os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", seconds)
        return
    import jax

    jax.config.update("jax_compilation_cache_dir", directory)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", float(seconds))
