"""Progress of the pipeline: which stage, which run, how far, how long left.

The stages report to a :class:`Progress` object; it prints one line per event
(``[collect] HalfCheetah-v5/sac/seed-1  checkpoint 12/30  0.9 s  ~20 s left``) and
passes every event to an optional ``on_event`` hook, which tests and other
front-ends use (the hook may raise, e.g. ``KeyboardInterrupt``, to stop the
pipeline at a chosen point).

The time left is the mean time of the items *done* so far in this stage and run
(skipped items cost nothing and are left out) times the items still to do.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TextIO

__all__ = ["Event", "Progress", "format_seconds"]


@dataclass(frozen=True)
class Event:
    """One progress report."""

    stage: str
    """``train``, ``collect``, ``analyze``, ``summarize`` or ``pipeline``."""
    run: str
    """The run (``<env-id>/<algo>/seed-<k>``) or experiment it concerns."""
    done: int
    """Items finished so far in this stage and run (done or skipped)."""
    total: int
    """Items in this stage and run."""
    action: str
    """``start``, ``done``, ``skip``, ``redo`` (a bad or stale output found), ``finish``, ``info``."""
    detail: str = ""
    seconds: float = 0.0
    """Seconds the item took (``done``), or the stage took (``finish``)."""
    eta: float | None = None
    """Estimated seconds left in this stage and run, when known."""


def format_seconds(seconds: float) -> str:
    """A duration for people: tenths below 10 s, then seconds, minutes, hours.

    >>> [format_seconds(s) for s in (4.25, 42, 185, 3720)]
    ['4.2 s', '42 s', '3 min 05 s', '1 h 02 min']
    """
    seconds = max(0.0, float(seconds))
    if seconds < 60:
        return f"{seconds:.1f} s" if seconds < 10 else f"{seconds:.0f} s"
    minutes, sec = divmod(round(seconds), 60)
    if minutes < 60:
        return f"{minutes} min {sec:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


@dataclass
class _Tracker:
    progress: Progress
    stage: str
    run: str
    total: int
    done: int = 0
    worked: int = 0
    work_seconds: float = 0.0
    started: float = field(default_factory=time.perf_counter)

    def _eta(self) -> float | None:
        if not self.worked:
            return None
        return self.work_seconds / self.worked * (self.total - self.done)

    def skip(self, detail: str) -> None:
        self.done += 1
        self.progress.emit(Event(self.stage, self.run, self.done, self.total, "skip", detail, eta=self._eta()))

    def redo(self, detail: str) -> None:
        self.progress.emit(Event(self.stage, self.run, self.done, self.total, "redo", detail))

    def done_item(self, detail: str, seconds: float) -> None:
        self.done += 1
        self.worked += 1
        self.work_seconds += seconds
        event = Event(self.stage, self.run, self.done, self.total, "done", detail, seconds, self._eta())
        self.progress.emit(event)

    def finish(self, detail: str = "") -> None:
        elapsed = time.perf_counter() - self.started
        self.progress.emit(Event(self.stage, self.run, self.done, self.total, "finish", detail, elapsed))


#: Default stream: whatever ``sys.stdout`` is when a line is printed (not when the object is made).
STDOUT = "stdout"


class Progress:
    """Prints pipeline events as lines on ``stream`` (``None``: silent) and forwards them to ``on_event``."""

    def __init__(
        self,
        stream: TextIO | str | None = STDOUT,
        on_event: Callable[[Event], None] | None = None,
        *,
        verbose: bool = False,
    ) -> None:
        self.stream = stream
        self.on_event = on_event
        self.verbose = verbose
        self.events: list[Event] = []

    def stage(self, stage: str, run: str, total: int, detail: str = "") -> _Tracker:
        """Start a stage for one run; the returned tracker reports its items."""
        tracker = _Tracker(self, stage, run, total)
        self.emit(Event(stage, run, 0, total, "start", detail))
        return tracker

    def emit_line(self, stage: str, run: str, text: str) -> None:
        """A free-form report (``action="info"``), e.g. a training epoch."""
        self.emit(Event(stage, run, 0, 0, "info", text))

    def emit(self, event: Event) -> None:
        self.events.append(event)
        if self.stream is not None and (self.verbose or event.action != "skip" or event.done == event.total):
            stream = sys.stdout if self.stream == STDOUT else self.stream
            stream.write(self.format(event) + "\n")
            stream.flush()
        if self.on_event is not None:
            self.on_event(event)

    @staticmethod
    def format(event: Event) -> str:
        head = f"[{event.stage}] {event.run}"
        if event.action == "info":
            return f"{head}  {event.detail}"
        if event.action == "start":
            return f"{head}  {event.total} to check" + (f"  ({event.detail})" if event.detail else "")
        if event.action == "finish":
            return f"{head}  finished in {format_seconds(event.seconds)}" + (
                f"  ({event.detail})" if event.detail else ""
            )
        parts = [head, f"{event.detail} ({event.done}/{event.total})"]
        if event.action == "done":
            parts.append(format_seconds(event.seconds))
        elif event.action in ("skip", "redo"):
            parts.append(event.action if event.action == "redo" else "already done")
        if event.eta is not None and event.done < event.total:
            parts.append(f"~{format_seconds(event.eta)} left")
        return "  ".join(parts)
