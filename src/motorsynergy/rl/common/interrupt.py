"""An interruptible block: Ctrl-C (SIGINT) or a scheduler's SIGTERM asks the loop to stop at a safe point.

Training cannot stop in the middle of an epoch without losing it (an episode is in flight, the buffer and the
learner are one step apart), so the first signal only sets :attr:`Interruptible.requested`; the loop finishes
the epoch, writes a resumable checkpoint and raises ``KeyboardInterrupt``. A second signal takes the default
action at once (abort without the checkpoint), for a user who cannot wait.
"""

from __future__ import annotations

import signal
import threading
from types import TracebackType
from typing import Any

__all__ = ["Interruptible"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interruptible:
    """``with Interruptible("motorsynergy train") as stop: ... if stop.requested: ...``.

    Signal handlers can only be installed from the main thread; elsewhere (a thread of a caller's own) the
    block runs without them and ``requested`` stays False.
    """

    def __init__(self, who: str) -> None:
        self.who = who
        self.requested = False
        self._previous: dict[int, Any] = {}

    def _on_signal(self, signum: int, frame: Any) -> None:
        self.requested = True
        name = "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name
        print(f"\n{self.who}: {name}: finishing this epoch, then writing a resumable checkpoint "
              "(a second signal aborts without it)", flush=True)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)

    def __enter__(self) -> Interruptible:
        if threading.current_thread() is threading.main_thread():
            self._previous = {signum: signal.getsignal(signum) for signum in _SIGNALS}
            for signum in _SIGNALS:
                signal.signal(signum, self._on_signal)
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}
