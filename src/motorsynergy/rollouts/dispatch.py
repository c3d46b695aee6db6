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

__all__ = ["XLA_SINGLE_THREAD", "prefer_single_threaded_xla", "prefer_sync_dispatch"]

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
