"""Provenance of a run: which command, code and version made each part of it.

Why: a figure must be traceable to the code and the command that produced its numbers, through
every interruption. ``run.json`` keeps ``history``, one entry per start or resume of training::

    {"event": "start" | "resume", "epoch": E0, "target_epochs": E, "started_at": ISO time,
     "buffer_restored": true | false | null (start), "overrides": {key: {"from": a, "to": b}},
     "seeds_vmapped": bool (this command trained its seeds in one vmapped call, which rounds
     differently from one seed a call), "learner_state": "leaves" | "flat" (how its learning call held
     the learner state; "flat" rounds differently), "command": "motorsynergy train ...", "pid": ..., "host": ...,
     "motorsynergy_version": ..., "git_commit": sha | null, "git_dirty": bool | null,
     "ended_at": ISO time, "end_epoch": E1, "end_status": "complete" | "interrupted" | "failed"}

and ``provenance``, the same code fields for the latest command. The git commit is the one of the
installed package's source tree, and only when that file is tracked by git (an editable install);
a wheel has none.
"""

from __future__ import annotations

import functools
import os
import shlex
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["code_provenance", "command_line", "history_entry", "now"]


def now() -> str:
    """UTC time, ISO 8601 to the second."""
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def command_line() -> str:
    """The command that runs this process, shell-quoted (``motorsynergy train --env ...``)."""
    argv = list(sys.argv)
    if argv and Path(argv[0]).name in ("__main__.py", "motorsynergy"):
        argv[0] = "motorsynergy"
    return " ".join(shlex.quote(a) for a in argv)


def _git(folder: Path, *args: str) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True, timeout=5,
                             check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def code_provenance() -> dict[str, Any]:
    """``motorsynergy_version``, ``git_commit`` and ``git_dirty`` of the installed package."""
    import motorsynergy

    package = Path(motorsynergy.__file__).resolve().parent
    info: dict[str, Any] = {"motorsynergy_version": motorsynergy.__version__, "git_commit": None,
                            "git_dirty": None}
    if _git(package, "ls-files", "--error-unmatch", "__init__.py") is None:
        return info  # not a tracked source tree (a wheel, or a venv inside some repository)
    info["git_commit"] = _git(package, "rev-parse", "HEAD")
    status = _git(package, "status", "--porcelain", "--untracked-files=no", "--", ".")
    info["git_dirty"] = None if status is None else bool(status)
    return info


def history_entry(event: str, epoch: int, target_epochs: int, *, buffer_restored: bool | None,
                  overrides: dict[str, Any], seeds_vmapped: bool = False,
                  learner_state: str = "leaves") -> dict[str, Any]:
    """One ``history`` entry of ``run.json`` (see the module docstring); ``ended_*`` are added at the end."""
    return {"event": event, "epoch": int(epoch), "target_epochs": int(target_epochs), "started_at": now(),
            "buffer_restored": buffer_restored, "overrides": overrides, "seeds_vmapped": seeds_vmapped,
            "learner_state": learner_state, "command": command_line(),
            "pid": os.getpid(), "host": socket.gethostname(), **code_provenance()}
