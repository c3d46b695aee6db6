"""Every ``motorsynergy`` command runs BLAS single-threaded unless the user says otherwise.

OpenBLAS splits a product between its threads by their number, so the synergy analysis's products gave
other last bits with two threads than with one (docs/reliability.md); ``reproduce``'s jobs always ran
with one, a command run by hand with one per core.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from motorsynergy.threads import SINGLE_THREAD_BLAS_ENV, prefer_single_threaded_blas

# What the command's process sees once numpy's BLAS is loaded: the number of threads of each BLAS.
_PROBE = """
from motorsynergy.cli import main
main(["envs"])
from threadpoolctl import threadpool_info
print("BLAS", sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}))
"""


def _blas_threads(extra_env: dict[str, str]) -> str:
    env = {k: v for k, v in os.environ.items() if k not in SINGLE_THREAD_BLAS_ENV}
    env.update(extra_env)
    done = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout.strip().splitlines()[-1]


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: BLAS has one thread whatever is set")
def test_a_command_uses_one_blas_thread_where_blas_would_use_every_core():
    assert _blas_threads({}) == "BLAS [1]"


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: BLAS has one thread whatever is set")
def test_the_users_own_thread_count_is_kept():
    assert _blas_threads({"OPENBLAS_NUM_THREADS": "2"}) == "BLAS [2]"


def test_it_changes_nothing_once_numpy_is_loaded(monkeypatch):
    import numpy  # noqa: F401  (loaded, as in this test process)

    for key in SINGLE_THREAD_BLAS_ENV:
        monkeypatch.delenv(key, raising=False)
    assert prefer_single_threaded_blas() is False
    assert not any(key in os.environ for key in SINGLE_THREAD_BLAS_ENV)
