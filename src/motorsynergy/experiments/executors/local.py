"""The local executor: a plan's jobs in worker processes on this machine, N at a time, each worker running
job after job (``python -m motorsynergy.experiments.worker --serve``)."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path

from motorsynergy.experiments.jobs import (
    JobResult,
    last_error,
    prepare_job,
    read_status,
    with_parent_death_signal,
    worker_args,
    worker_argv,
    worker_command,
    worker_env,
)
from motorsynergy.experiments.overview import Overview
from motorsynergy.experiments.plan import Job, Plan

__all__ = ["ONE_PROCESS_PER_JOB_ENV", "reuses_workers", "run_local", "stop_workers"]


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


#: Set to 1 to start a fresh process for every job (as before reuse): more isolation, 2.5-3 s more per job.
ONE_PROCESS_PER_JOB_ENV = "MOTORSYNERGY_ONE_PROCESS_PER_JOB"


def reuses_workers() -> bool:
    """Whether the local executor's workers run job after job: unless ``$MOTORSYNERGY_ONE_PROCESS_PER_JOB``
    is 1, or on Windows, whose ``select`` cannot wait on the workers' pipes."""
    return os.name != "nt" and os.environ.get(ONE_PROCESS_PER_JOB_ENV, "0").strip() != "1"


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


class _Worker:
    """One worker process of :func:`run_local` and the job it runs (``None`` while it waits for one).

    With ``serve`` it is ``python -m motorsynergy.experiments.worker --serve``: it takes job after job on
    its standard input and answers each on its standard output; otherwise it runs one job and exits.
    """

    def __init__(self, argv: list[str], env: dict[str, str], log: Path, *, serve: bool) -> None:
        self.serve = serve
        self.job: Job | None = None
        self.given = 0  # jobs given to this process so far
        self.started = 0.0
        self.log = self.status = log  # the current job's log and status file, from give() on
        with open(log, "ab") as handle:  # what it prints before its first job is that job's
            self.process = subprocess.Popen(argv, env=env, stderr=handle,
                                            stdin=subprocess.PIPE if serve else None,
                                            stdout=subprocess.PIPE if serve else handle)

    def give(self, plan: Plan, job: Job, results: str | Path, log: Path, status: Path) -> None:
        self.job, self.started, self.log, self.status = job, time.time(), log, status
        self.given += 1
        if self.serve:
            assert self.process.stdin is not None
            request = {"args": worker_args(plan, job, results, status), "log": str(log)}
            self.process.stdin.write((json.dumps(request) + "\n").encode())
            self.process.stdin.flush()

    def ended_job(self) -> int | None:
        """The exit status of the job it ran, if that job has ended (the worker may run on, idle)."""
        if not self.serve:
            return self.process.poll()
        assert self.process.stdout is not None
        line = self.process.stdout.readline()
        if line:
            return int(json.loads(line)["code"])
        return self.process.wait()  # it ended without an answer: a crash, a signal

    def close(self) -> None:
        """Let an idle serving worker end (end of its input), and reap it."""
        if self.serve and self.process.stdin is not None and not self.process.stdin.closed:
            try:
                self.process.stdin.close()
            except OSError:
                pass
        try:
            self.process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def _wait_for_a_job(workers: Sequence[_Worker], poll: float) -> list[_Worker]:
    """The busy workers whose job has something to report, waiting at most ``poll`` seconds for one: a
    serving worker's answer (or its end) makes its pipe readable at once, a one-job worker's end is seen
    within 50 ms (:func:`_wait_for_an_exit`)."""
    busy = [w for w in workers if w.job is not None]
    if not busy:
        return []
    if busy[0].serve:
        ready, _, _ = select.select([w.process.stdout for w in busy], [], [], poll)
        return [w for w in busy if w.process.stdout in ready]
    _wait_for_an_exit([w.process for w in busy], poll)
    return [w for w in busy if w.process.poll() is not None]


def run_local(plan: Plan, jobs: Sequence[Job], results: str | Path, experiment: Path, n_jobs: int,
              overview: Overview, *, poll: float = 1.0, reuse: bool | None = None) -> list[JobResult]:
    """Run ``jobs`` on ``n_jobs`` worker processes until all have ended (or Ctrl-C).

    With ``reuse`` (the default unless ``$MOTORSYNERGY_ONE_PROCESS_PER_JOB`` is 1) a worker runs job after
    job in one process (:func:`motorsynergy.experiments.worker.serve`), and a job that did not end well ends
    its worker, so that the next job starts in a fresh one.
    """
    if reuse is None:
        reuse = reuses_workers()
    queue = list(jobs)
    workers: list[_Worker] = []
    out: list[JobResult] = []
    # on a GPU every worker would take 75 % of its memory, vmapped or not; a CPU ignores the fraction
    env = worker_env(gpu_processes=n_jobs, side_by_side=n_jobs)
    try:
        while queue or any(w.job is not None for w in workers):
            while queue and sum(w.job is not None for w in workers) < n_jobs:
                job = queue.pop(0)
                files = prepare_job(job, experiment, overview, out)
                if files is None:  # finished earlier
                    continue
                log, status = files
                worker = next((w for w in workers if w.job is None), None)
                if worker is None:
                    argv = [*worker_command(), "--serve"] if reuse else worker_argv(plan, job, results, status)
                    # SIGTERM when this process dies, even by kill -9: the worker checkpoints and stops
                    worker = _Worker(with_parent_death_signal(argv, signal.SIGTERM), env, log, serve=reuse)
                    workers.append(worker)
                worker.give(plan, job, results, log, status)
                overview.job_started(job)
            ready = _wait_for_a_job(workers, poll)
            overview.update({w.job.label: read_status(w.status) for w in workers if w.job is not None})
            for worker in ready:
                job, code = worker.job, worker.ended_job()
                assert job is not None and code is not None
                result = JobResult(job, code, time.time() - worker.started, worker.log,
                                   "" if code == 0 else last_error(worker.log), reused=worker.given > 1)
                worker.job = None
                if not worker.serve or code != 0 or worker.process.poll() is not None:
                    worker.close()
                    workers.remove(worker)
                out.append(result)
                overview.job_finished(result)
    except KeyboardInterrupt:
        stop_workers([(w.process, w.log) for w in workers if w.job is not None])
        raise
    finally:
        for worker in workers:
            if worker.job is None or worker.process.poll() is not None:
                worker.close()
    return out
