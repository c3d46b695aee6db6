"""Single-threaded BLAS for the processes that compute results, so their numbers repeat bit for bit.

Why: the synergy analysis is a few large products and one SVD per checkpoint (``m @ m.T`` of an
``(episodes, time x joints)`` matrix, ``motorsynergy.synergy.decomposition``), and OpenBLAS splits a product
between its threads by their number, which changes the order of its sums: the same rollouts analysed with
one and with two BLAS threads gave synergy tables that differ in the last bits (one run of the twelve
of Paper 1's quick plan; docs/reliability.md). ``reproduce``'s job processes always ran BLAS with one
thread; a command run by hand used one per core. Now every ``motorsynergy`` command uses one, unless the
user set the variables: the analysis is closed-form and takes about a second for a plan, so nothing of
speed is lost, and one single-threaded process per core is the project's model anyway.

The variables are read once, when numpy loads OpenBLAS, so they must be set before numpy is imported.
"""

from __future__ import annotations

import os
import sys

__all__ = ["SINGLE_THREAD_BLAS_ENV", "prefer_single_threaded_blas"]

#: One BLAS/OpenMP thread, whichever BLAS numpy and scipy were built with.
SINGLE_THREAD_BLAS_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def prefer_single_threaded_blas() -> bool:
    """Set :data:`SINGLE_THREAD_BLAS_ENV` where the user did not, if numpy is not imported yet.

    Returns whether it could (``False`` once numpy is loaded: its BLAS then keeps the threads it has).
    """
    if "numpy" in sys.modules:
        return False
    for key, value in SINGLE_THREAD_BLAS_ENV.items():
        os.environ.setdefault(key, value)
    return True
