"""The collect stage of several runs at once: one process per free core, each collecting whole runs.

Why: collection is physics-bound and single-threaded (docs/pipeline.md, 'Collection'), and a pipeline
with several runs (``motorsynergy run --seeds 1 2 3``, ``motorsynergy collect <experiment>``, the demo, a
GPU job that trained a run's seeds together) collected them one after the other while the other cores
idled. Each child process runs :func:`~motorsynergy.experiments.collect.collect_run` on one run at a
time, under that run's own lock, with single-threaded XLA on the CPU and synchronous dispatch (it only
evaluates policies), and sends its progress events back, so that the parent's :class:`Progress` shows
them (lines, status files) as if it had collected them itself. The files are those of collecting in one
process on the CPU, bit for bit (tested): a run's rollouts depend only on its checkpoints and the
collection settings. (On a GPU machine a job's own process would evaluate its policies on the GPU, whose
float32 products may differ in the last bits; never measured, no GPU was lent.)

How many processes: :func:`collect_processes` -- one per core this process may run on, one per run at
most, and no more than ``$MOTORSYNERGY_COLLECT_PROCESSES`` (``reproduce`` sets it to each job's share of
the cores, so that side-by-side jobs do not oversubscribe them).

Child processes are started with ``spawn`` (a fresh interpreter: JAX is not fork-safe once it has
started), which imports the parent's main module again: so only code that runs under
``if __name__ == "__main__":`` (the ``motorsynergy`` command, ``reproduce``'s workers) asks for more than
one process; the library's default is one, in-process. An env id registered at run time (a test env, a
user's ``gymnasium.register``) is handed to the children; with a reward term added at run time the runs
are collected in-process, since a child's envs would lack it.
"""

from __future__ import annotations

import os
import queue as queue_module
import signal
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from motorsynergy.experiments.collect import CollectReport, collect_run, run_label
from motorsynergy.experiments.progress import Event, Progress
from motorsynergy.rollouts import CollectConfig

__all__ = ["PROCESSES_ENV", "collect_processes", "collect_runs"]

#: Environment variable capping :func:`collect_processes` (``reproduce`` sets it per job).
PROCESSES_ENV = "MOTORSYNERGY_COLLECT_PROCESSES"

_events: Any = None  # the child's queue back to the parent (set by _start_child)


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity, which ``taskset`` and batch systems set)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def collect_cap(limit: int) -> int:
    """``limit`` lowered to ``$MOTORSYNERGY_COLLECT_PROCESSES`` when that is set (a malformed value is ignored).

    >>> collect_cap(4) <= 4
    True
    """
    cap = os.environ.get(PROCESSES_ENV, "").strip()
    if cap:
        try:
            return min(int(limit), max(1, int(cap)))
        except ValueError:
            pass  # a malformed cap is ignored: it only ever lowers the count
    return int(limit)


def collect_processes(n_runs: int) -> int:
    """Processes for collecting ``n_runs`` runs: ``min(n_runs, usable cores, $MOTORSYNERGY_COLLECT_PROCESSES)``.

    >>> collect_processes(1)
    1
    """
    return max(1, min(int(n_runs), collect_cap(usable_cores())))


def _specs_for_children(runs: Sequence[Path]) -> list[Any] | None:
    """Gymnasium's specs of the runs' env ids (from their ``run.json``), for a fresh child to register; None
    when a child could not build the same envs (:func:`_specs_for_ids`) or a ``run.json`` is unreadable."""
    from motorsynergy.rundata import read_run_json

    try:
        ids = {str(read_run_json(run)["env_id"]) for run in runs}
    except Exception:  # an unreadable run.json (collect_run reports it)
        return None
    return _specs_for_ids(ids)


def _specs_for_ids(env_ids: Sequence[str] | set[str]) -> list[Any] | None:
    """Gymnasium's specs of ``env_ids``, for a fresh child to register; None when a child could not build
    the same envs.

    A child knows every id of :mod:`motorsynergy.tasks` and Gymnasium from its imports, but not an id
    registered at run time (a test env, a user's ``gymnasium.register``): those specs are handed over,
    when they pickle. A reward term added with :func:`motorsynergy.tasks.terms.register_term` would be
    missing from a child's envs (other rewards, other info terms): then the runs are collected here.
    """
    import pickle

    import gymnasium

    from motorsynergy.tasks.terms import added_term_keys

    if added_term_keys():
        return None
    try:
        specs = [gymnasium.registry[env_id] for env_id in sorted(set(env_ids)) if env_id in gymnasium.registry]
        pickle.dumps(specs)
    except Exception:  # a spec that does not pickle
        return None
    return specs


def _start_child(events: Any, compilation_cache: bool, specs: Sequence[Any] = ()) -> None:
    """Set up a collecting child: Ctrl-C is the parent's to handle, XLA single-threaded and synchronous,
    and the parent's run-time env registrations."""
    global _events
    import gymnasium

    for spec in specs:
        gymnasium.registry.setdefault(spec.id, spec)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the children (files are written atomically)
    import jax

    from motorsynergy.rollouts import dispatch

    # the CPU, never a GPU: a child must not take a share of the GPU's memory that the job's own process holds
    # (policy calls on 10 observations are latency-bound anyway)
    jax.config.update("jax_platforms", "cpu")
    dispatch.prefer_single_threaded_xla()
    dispatch.prefer_sync_dispatch()  # this process only evaluates policies: synchronous calls are ~2x cheaper
    if compilation_cache:
        dispatch.use_compilation_cache()
    _events = events
    events.put(("pid", os.getpid()))


def _collect_in_child(run: str, config: CollectConfig, every: int, epochs: Sequence[int] | None,
                      all_checkpoints: bool) -> CollectReport:
    """One run's collect stage in a child; its progress events go to the parent, then an end marker."""
    try:
        return collect_run(run, config, every=every, epochs=epochs, all_checkpoints=all_checkpoints,
                           progress=Progress(None, on_event=_events.put))
    finally:
        _events.put(("end", run))


def collect_runs(runs: Sequence[str | os.PathLike[str]], config: CollectConfig | None = None, *, every: int = 1,
                 epochs: Sequence[int] | None = None, progress: Progress | None = None,
                 all_checkpoints: bool = False, processes: int = 1) -> dict[str, CollectReport]:
    """:func:`~motorsynergy.experiments.collect.collect_run` for every run, ``processes`` runs at a time.

    Returns each run's report by :func:`~motorsynergy.experiments.collect.run_label`, in the order of
    ``runs``. With one process (or one run) the runs are collected here, in order; otherwise in child
    processes (module docstring): the first error of a run is raised here once every run has ended, and
    Ctrl-C (or any exception here) stops every child at once.
    """
    runs = [Path(run) for run in runs]
    config = config or CollectConfig()
    progress = progress or Progress()
    n = max(1, min(int(processes), len(runs)))
    specs = _specs_for_children(runs) if n > 1 else None
    if specs is None:
        return {run_label(run): collect_run(run, config, every=every, epochs=epochs, progress=progress,
                                            all_checkpoints=all_checkpoints) for run in runs}
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    import jax

    context = multiprocessing.get_context("spawn")
    events = context.Queue()
    progress.emit_line("collect", f"{len(runs)} runs", f"{n} processes side by side")
    children: set[int] = set()
    pool = ProcessPoolExecutor(n, mp_context=context, initializer=_start_child,
                               initargs=(events, bool(jax.config.jax_compilation_cache_dir), specs))
    try:
        futures = {str(run): pool.submit(_collect_in_child, str(run), config, every, epochs, all_checkpoints)
                   for run in runs}
        ended: set[str] = set()
        while True:
            try:
                item = events.get(timeout=0.2)
            except queue_module.Empty:
                item = None
            if isinstance(item, Event):
                progress.emit(item)
            elif isinstance(item, tuple) and item[0] == "pid":
                children.add(int(item[1]))
            elif isinstance(item, tuple) and item[0] == "end":
                ended.add(str(item[1]))
            # done, and every event of a run that returned is shown (a crashed child sends no end marker)
            if all(f.done() for f in futures.values()) and ended >= {
                    run for run, f in futures.items() if f.exception() is None}:
                break
        return {run_label(Path(run)): future.result() for run, future in futures.items()}
    except BaseException:
        while True:  # children that started after the last look at the queue
            try:
                item = events.get_nowait()
            except (queue_module.Empty, OSError, ValueError):
                break
            if isinstance(item, tuple) and item[0] == "pid":
                children.add(int(item[1]))
        for pid in children:
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
