"""Collection while the runs train: checkpoints rolled out as they appear, on cores the training leaves free.

Why: a pipeline used to collect only after its last training step, although every checkpoint on the
grid is final once written, and collection is single-threaded physics (docs/pipeline.md,
'Collection'). One training process keeps about 1.5 cores busy on a CPU (JAX's asynchronous dispatch
overlaps the env step with the update) and none on a GPU machine, so a machine with more cores than
that idles through the training. Here, while the runs train, child processes poll the runs' checkpoint
folders and collect every new grid checkpoint; the collect stage that follows finds those files
current and skips them (it collects the rest, side by side, :mod:`.parallel_collect`).

Why this is safe without the run's lock (which the trainer holds): the pipeline that starts the
children holds the experiment's lock, so no other command writes these runs; the trainer writes only
``checkpoints/`` (each checkpoint renamed into place complete), ``run.json`` and ``progress.csv``, and
the pipeline writes its manifest records before the children start; the children are the only writers of
``rollouts/`` and of the manifest's rollout records until the pipeline stops them, which it does before
its collect stage. A child checks for the stop between checkpoints, so a checkpoint it started is
finished and recorded. The files are those of the collect stage, bit for bit (tested): a child evaluates
on the CPU, single-threaded and synchronous, like :mod:`.parallel_collect`'s children.

How many processes: :func:`follow_processes` -- the usable cores (capped by
``$MOTORSYNERGY_COLLECT_PROCESSES``, which ``reproduce`` sets to each job's share) less what the training
takes, one per run at most. On Ctrl-C or an error of the training, the children are stopped at once
(SIGTERM, which a child turns into an exit that removes its half-written temporary file).
"""

from __future__ import annotations

import contextlib
import os
import queue as queue_module
import signal
from collections.abc import Iterator, Sequence
from typing import Any

from motorsynergy.experiments.collect import _EnvPool, collect_ready
from motorsynergy.experiments.parallel_collect import (
    _specs_for_ids,
    _start_child,
    collect_cap,
    usable_cores,
)
from motorsynergy.experiments.progress import Progress
from motorsynergy.rollouts import CollectConfig

__all__ = ["POLL_SECONDS", "TRAINING_CORES", "collect_while_training", "follow_processes"]

#: How often a child looks for new checkpoints when it found none (a checkpoint is an epoch apart).
POLL_SECONDS = 1.0

#: Cores one training process keeps busy on a CPU (docs/benchmarks.md, section 9: CPU time ≈ 1.5 × wall).
TRAINING_CORES = 2


def follow_processes(n_runs: int, *, training_cores: int = TRAINING_CORES) -> int:
    """Processes that may collect ``n_runs`` runs while they train: the usable cores (capped by
    ``$MOTORSYNERGY_COLLECT_PROCESSES``) less ``training_cores``, at most one per run, 0 when none is free.

    >>> follow_processes(3, training_cores=10_000)
    0
    """
    free = collect_cap(usable_cores()) - int(training_cores)
    return max(0, min(int(n_runs), free))


def _exit_on_sigterm(signum: int, frame: Any) -> None:
    raise SystemExit(128 + signum)  # unwinds through the atomic writes, which remove their temporary files


def _follow_in_child(runs: Sequence[str], config: CollectConfig, every: int, stop: Any, events: Any,
                     compilation_cache: bool, specs: Sequence[Any], parent: int) -> None:
    """A child's loop: collect every ready grid checkpoint of its runs, wait, again, until told to stop (or
    until its parent, pid ``parent``, is gone: a killed pipeline must not leave it polling)."""
    _start_child(events, compilation_cache, specs)
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    pool = _EnvPool()
    given_up: set[str] = set()
    try:
        while not stop.is_set() and os.getppid() == parent:
            worked = False
            for run in runs:
                if run in given_up or stop.is_set():
                    continue
                try:
                    epochs = collect_ready(run, config, every=every, should_stop=stop.is_set, pool=pool)
                except Exception:  # the collect stage meets it again and reports it properly
                    given_up.add(run)
                    continue
                if epochs:
                    worked = True
                    events.put(("collected", run, epochs))
            if not worked:
                stop.wait(POLL_SECONDS)
    finally:
        pool.close()


@contextlib.contextmanager
def collect_while_training(runs: Sequence[str | os.PathLike[str]], env_ids: Sequence[str],
                           config: CollectConfig, *, every: int = 1, progress: Progress | None = None,
                           processes: int = 1) -> Iterator[None]:
    """Collect the grid checkpoints of ``runs`` in ``processes`` child processes while the ``with`` body
    trains them (module docstring); on leaving, wait for the children's current checkpoints and stop them.

    ``env_ids`` are the runs' env ids (their ``run.json`` may not exist yet), whose run-time registrations
    are handed to the children. Does nothing with ``processes`` < 1, or when a child could not build the
    same envs (a reward term added at run time). Must be called under ``if __name__ == "__main__":``
    (children are spawned).
    """
    runs = [str(run) for run in runs]
    n = max(0, min(int(processes), len(runs)))
    specs = _specs_for_ids(env_ids) if n else None
    if specs is None:
        yield
        return
    import multiprocessing

    import jax

    progress = progress or Progress()
    context = multiprocessing.get_context("spawn")
    stop, events = context.Event(), context.Queue()
    cache = bool(jax.config.jax_compilation_cache_dir)
    children = [context.Process(target=_follow_in_child, daemon=True, name=f"motorsynergy-follow-{i}",
                                args=(runs[i::n], config, every, stop, events, cache, specs, os.getpid()))
                for i in range(n)]
    for child in children:
        child.start()
    progress.emit_line("collect", f"{len(runs)} runs",
                       f"collecting checkpoints while training ({n} process{'es' if n > 1 else ''})")
    collected: dict[str, list[int]] = {}

    def drain() -> None:
        while True:
            try:
                item = events.get_nowait()
            except (queue_module.Empty, OSError, ValueError):
                return
            if isinstance(item, tuple) and item[0] == "collected":
                collected.setdefault(str(item[1]), []).extend(item[2])

    try:
        yield
    except BaseException:
        stop.set()
        for child in children:
            child.terminate()
        for child in children:
            child.join(5)
            if child.is_alive():
                child.kill()
                child.join()
        raise
    else:
        stop.set()
        for child in children:
            while child.is_alive():  # drained meanwhile: a child's queue must empty before it can exit
                drain()
                child.join(0.1)
    finally:
        drain()
        events.close()
    total = sum(len(epochs) for epochs in collected.values())
    failed = [child.exitcode for child in children if child.exitcode not in (0, None)]
    ended = f"; {len(failed)} process(es) ended early (exit code {failed[0]}), the collect stage does their part" \
        if failed else ""
    progress.emit_line("collect", f"{len(runs)} runs", f"{total} checkpoints collected while training{ended}")
