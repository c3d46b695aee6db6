"""The live overview of a plan's jobs: a line per running job and an overall time left."""

from __future__ import annotations

import heapq
import time
from collections.abc import Mapping, Sequence
from typing import Any, TextIO

from motorsynergy.experiments.jobs import JobResult
from motorsynergy.experiments.plan import Job
from motorsynergy.experiments.progress import format_seconds

__all__ = ["Overview"]


class Overview:
    """One live view of every job: a line per running job (stage, bar, time left) and an overall ETA.

    On a terminal the block is redrawn in place (ANSI); in a log file it prints a line when a job
    starts or ends and a summary line every ``every`` seconds, so a long plan prints a few hundred
    lines, not thousands.
    """

    def __init__(self, title: str, jobs: Sequence[Job], n_workers: int, stream: TextIO | None = None,
                 *, every: float = 60.0, tty: bool | None = None,
                 estimates: Mapping[str, float] | None = None,
                 after_training: Mapping[str, float] | None = None) -> None:
        self.title = title
        self.estimates = dict(estimates or {})
        #: per job label, the estimated seconds of its collection (``JobCost.collect_seconds``): what is
        #: left once its training stage's own time left has run out
        self.after_training = dict(after_training or {})
        self.jobs = list(jobs)
        self.n_workers = max(1, n_workers)
        self.stream = stream
        self.tty = bool(getattr(stream, "isatty", lambda: False)()) if tty is None else tty
        self.every = every
        self.status: dict[str, dict[str, Any]] = {}
        self.started: dict[str, float] = {}
        self.finished: dict[str, JobResult] = {}
        self.drawn = 0
        self.last_line = 0.0

    # events from the executor
    def job_started(self, job: Job, quiet: bool = False) -> None:
        self.started[job.label] = time.time()
        if not quiet:
            self._line(f"start  {job.label}")

    def job_finished(self, result: JobResult) -> None:
        self.finished[result.job.label] = result
        if result.skipped:
            self._line(f"done   {result.job.label} (finished earlier)")
            return
        word = "done  " if result.ok else "FAILED"
        tail = f"  {result.error}" if result.error else ""
        self._line(f"{word} {result.job.label} in {format_seconds(result.seconds)}{tail}")

    def update(self, statuses: dict[str, dict[str, Any]]) -> None:
        self.status.update(statuses)
        if self.tty:
            self._redraw()
        elif time.time() - self.last_line >= self.every:
            self._line(self.header())

    # text
    def seconds_per_step(self) -> float | None:
        done = self._measured()
        if done:
            return sum(r.seconds for r in done) / sum(r.job.env_steps for r in done)
        rates = []
        for label, start in self.started.items():
            status = self.status.get(label, {})
            job = next((j for j in self.jobs if j.label == label), None)
            if job and status.get("stage") == "train" and status.get("eta") is not None:
                rates.append((time.time() - start + float(status["eta"])) / job.env_steps)
        return sum(rates) / len(rates) if rates else None

    def _measured(self) -> list[JobResult]:
        return [r for r in self.finished.values() if r.ok and not r.skipped and r.seconds > 30]

    def calibration(self) -> float:
        """Measured over estimated seconds of the finished jobs that have an estimate (1 before any)."""
        done = [r for r in self._measured() if r.job.label in self.estimates]
        estimated = sum(self.estimates[r.job.label] for r in done)
        return sum(r.seconds for r in done) / estimated if estimated > 0 else 1.0

    def job_seconds(self, job: Job, rate: float | None, calibration: float) -> float | None:
        """A job's expected seconds: ``plan``'s estimate x ``calibration`` (:meth:`calibration`), else its
        steps x ``rate`` (:meth:`seconds_per_step`)."""
        if job.label in self.estimates:
            return self.estimates[job.label] * calibration
        return job.env_steps * rate if rate is not None else None

    def eta(self) -> float | None:
        """Seconds until the last job ends; ``None`` when a job's time is not known.

        Each running job has its stage's own time left (in training, plus its collection after it:
        ``after_training`` x :meth:`calibration`), else, between stages, its expected seconds
        (:meth:`job_seconds`) minus those it has run. The queued jobs are then given, longest first as
        the executor takes them, to whichever worker is free first, and the time left is when the last
        one ends. (The sum over the workers that this replaced said "9.4 s left" with two jobs running on
        two workers and 22 s left: the mean of two jobs' remainders, not the longer one.)
        """
        rate, calibration = self.seconds_per_step(), self.calibration()  # once, not per job
        running = [j for j in self.jobs if j.label in self.started and j.label not in self.finished]
        queued = [j for j in self.jobs if j.label not in self.started]
        now = time.time()
        busy: list[float] = []  # when each busy worker is free again
        for job in running:
            status = self.status.get(job.label, {})
            own = float(status.get("eta") or 0.0)
            expected = self.job_seconds(job, rate, calibration)
            if own > 0:
                training = status.get("stage") == "train"
                busy.append(own + (self.after_training.get(job.label, 0.0) * calibration if training else 0.0))
            elif expected is not None:
                busy.append(max(expected - (now - self.started[job.label]), 0.0))
            else:
                return None
        queue = []
        for job in queued:
            expected = self.job_seconds(job, rate, calibration)
            if expected is None:
                return None
            queue.append(expected)
        free = busy + [0.0] * max(self.n_workers - len(busy), 0)  # never empty: n_workers >= 1
        heapq.heapify(free)
        for seconds in sorted(queue, reverse=True):
            heapq.heappush(free, heapq.heappop(free) + seconds)
        left = max(free)  # 0 when nothing runs or waits
        return max(left, 1.0) if running else left  # never "0 s left" while a job runs

    def header(self) -> str:
        done = sum(r.ok for r in self.finished.values())
        failed = len(self.finished) - done
        running = len(self.started) - len(self.finished)
        queued = len(self.jobs) - len(self.started)
        eta = self.eta() if running or queued else None  # nothing left to estimate once all have ended
        left = f" — about {format_seconds(eta)} left" if eta is not None else ""
        return (f"[reproduce] {self.title}: {done}/{len(self.jobs)} done, {running} running, {queued} queued, "
                f"{failed} failed{left}")

    def job_line(self, job: Job) -> str:
        status = self.status.get(job.label, {})
        stage = status.get("stage", "start")
        done, total = int(status.get("done") or 0), int(status.get("total") or 0)
        bar = ""
        if total:
            filled = round(20 * done / total)
            bar = f" [{'#' * filled}{'.' * (20 - filled)}] {done}/{total}"
        eta = status.get("eta")
        left = f"  ~{format_seconds(float(eta))} left" if eta is not None else ""
        values = "".join(f"  {k} {float(v):.4g}" for k, v in (status.get("values") or {}).items())
        return f"  {job.label:<32} {stage:<8}{bar}{left}{values}"

    def _line(self, text: str) -> None:
        self.last_line = time.time()
        if self.stream is None:
            return
        if self.tty:
            self._clear()
        print(text, file=self.stream, flush=True)
        if self.tty:
            self._redraw()

    def _clear(self) -> None:
        if self.drawn and self.stream is not None:
            self.stream.write(f"\x1b[{self.drawn}F\x1b[J")
            self.drawn = 0

    def _redraw(self) -> None:
        if self.stream is None:
            return
        self._clear()
        running = [j for j in self.jobs if j.label in self.started and j.label not in self.finished]
        lines = [self.header()] + [self.job_line(j) for j in running]
        self.stream.write("\n".join(lines) + "\n")
        self.stream.flush()
        self.drawn = len(lines)

    def close(self) -> None:
        if self.tty:
            self._clear()
        if self.stream is not None:
            print(self.header(), file=self.stream, flush=True)
