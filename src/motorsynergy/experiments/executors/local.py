"""The local executor: a plan's jobs as subprocesses on this machine, N at a time."""

from __future__ import annotations

import signal
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from motorsynergy.experiments.jobs import (
    JobResult,
    last_error,
    prepare_job,
    read_status,
    with_parent_death_signal,
    worker_argv,
    worker_env,
)
from motorsynergy.experiments.overview import Overview
from motorsynergy.experiments.plan import Job, Plan

__all__ = ["run_local", "stop_workers"]


#: What a worker's trainer prints when a signal reached it (rl.common.loop).
_SIGNAL_SEEN = "finishing this epoch, then writing a resumable checkpoint"


def stop_workers(workers: Sequence[tuple[subprocess.Popen[bytes], Path]], *, grace: float = 3.0,
                  timeout: float = 120.0) -> None:
    """Stop running workers so that each writes a resumable checkpoint first.

    A Ctrl-C on the terminal reaches every worker already (one process group); a second SIGINT
    would abort a worker without its checkpoint. So wait ``grace`` seconds, send SIGINT only to the
    workers whose log does not show the signal, then wait for all (killing any after ``timeout``).
    """
    import signal

    time.sleep(grace)
    for process, log in workers:
        if process.poll() is None:
            try:
                text = log.read_text(encoding="utf-8", errors="replace")
                seen = _SIGNAL_SEEN in text.rsplit("\n=== ", 1)[-1]  # this attempt's part of the log
            except OSError:
                seen = False
            if not seen:
                process.send_signal(signal.SIGINT)
    for process, _ in workers:
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()


def _wait_for_an_exit(processes: Sequence[subprocess.Popen[bytes]], poll: float, *, step: float = 0.05) -> None:
    """Sleep ``poll`` seconds, or less as soon as one of ``processes`` has ended.

    Why not a plain ``sleep(poll)``: a job that ended would leave its core idle until the next poll, half a
    poll per job on average (0.5 s of a 1 s poll: ~0.4 % of a quick plan's jobs); checking an exit is a
    ``waitpid`` with ``WNOHANG``, microseconds.
    """
    deadline = time.monotonic() + poll
    while processes and all(process.poll() is None for process in processes):
        left = deadline - time.monotonic()
        if left <= 0:
            return
        time.sleep(min(step, left))


def run_local(plan: Plan, jobs: Sequence[Job], results: str | Path, experiment: Path, n_jobs: int,
              overview: Overview, *, poll: float = 1.0) -> list[JobResult]:
    """Run ``jobs`` as subprocesses, ``n_jobs`` at a time, until all have ended (or Ctrl-C)."""
    queue = list(jobs)
    running: dict[str, tuple[Job, subprocess.Popen[bytes], float, Path, Path, Any]] = {}
    out: list[JobResult] = []
    # on a GPU every worker would take 75 % of its memory, vmapped or not; a CPU ignores the fraction
    env = worker_env(gpu_processes=n_jobs, side_by_side=n_jobs)
    try:
        while queue or running:
            while queue and len(running) < n_jobs:
                job = queue.pop(0)
                files = prepare_job(job, experiment, overview, out)
                if files is None:  # finished earlier
                    continue
                log, status = files
                handle = open(log, "ab")
                # SIGTERM when this process dies, even by kill -9: the worker checkpoints and stops
                argv = with_parent_death_signal(worker_argv(plan, job, results, status), signal.SIGTERM)
                process = subprocess.Popen(argv, stdout=handle, stderr=subprocess.STDOUT, env=env)
                running[job.label] = (job, process, time.time(), log, status, handle)
                overview.job_started(job)
            _wait_for_an_exit([entry[1] for entry in running.values()], poll)
            overview.update({label: read_status(entry[4]) for label, entry in running.items()})
            for label in list(running):
                job, process, started, log, status, handle = running[label]
                if process.poll() is None:
                    continue
                handle.close()
                del running[label]
                result = JobResult(job, process.returncode, time.time() - started, log,
                                   "" if process.returncode == 0 else last_error(log))
                out.append(result)
                overview.job_finished(result)
    except KeyboardInterrupt:
        stop_workers([(entry[1], entry[3]) for entry in running.values()])
        for entry in running.values():
            entry[5].close()
        raise
    return out
