"""The report stage: ``<experiment>/report.html``, redone only when a table, a run.json or a video changed.

Its fingerprint is the package version and the digest of every file the page is made from
(``run.json``, ``progress.csv``, ``synergy.csv``, ``synergy_long.csv``, ``summary.csv``, the names and
sizes of ``videos/*``), so re-running a finished experiment skips it, and a new checkpoint, a
re-analysis or a new video redoes it. The page is made by :func:`motorsynergy.report.write_report`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from motorsynergy.experiments.analyze import _make_unless_current
from motorsynergy.experiments.manifest import Manifest, file_digest, fingerprint
from motorsynergy.experiments.progress import Progress

__all__ = ["env_joint_names", "report_stage"]

_INPUTS = ("run.json", "progress.csv", "synergy.csv", "synergy_long.csv")


def env_joint_names(env_id: str, env_kwargs: Mapping[str, Any] | None = None) -> list[str] | None:
    """The actuated joints' names of an env (``task_info.joint_names``), or None when it cannot be made."""
    try:
        from motorsynergy.tasks import make

        env = make(env_id, **dict(env_kwargs or {}))
        try:
            return list(env.unwrapped.task_info.joint_names)
        finally:
            env.close()
    except Exception:  # an unknown or foreign env id: the figures fall back to "joint 1..D"
        return None


def report_stage(experiment: str | os.PathLike[str], *, progress: Progress | None = None,
                 runs: Sequence[Path] | None = None) -> tuple[Path, bool]:
    """Write ``<experiment>/report.html`` unless it is current; print its path; return ``(path, redone)``.

    ``runs``: only these run folders (a plan's at its scale); the others are named on the page and left out.
    """
    from motorsynergy import __version__
    from motorsynergy.report import write_report

    experiment = Path(experiment)
    progress = progress or Progress()
    files = sorted(p for name in _INPUTS for p in experiment.glob(f"*/*/seed-*/{name}"))
    if runs is not None:  # the plan's runs only; the set of runs is part of the fingerprint
        from motorsynergy.synergy.summary import select_runs

        kept = {r.resolve() for r in select_runs(sorted({p.parent for p in files}), runs)[0]}
        files = [p for p in files if p.parent.resolve() in kept]
    files += [experiment / "summary.csv"] if (experiment / "summary.csv").is_file() else []
    videos = sorted(experiment.glob("*/*/seed-*/videos/*"))
    # rollouts (the components and similarity figures read them) by name and size: a recollection redoes the page
    rollouts = sorted(experiment.glob("*/*/seed-*/rollouts/*.npz"))
    wanted = fingerprint(
        "report",
        __version__,
        [(p.relative_to(experiment).as_posix(), file_digest(p)) for p in files],
        [(p.relative_to(experiment).as_posix(), p.stat().st_size) for p in videos + rollouts],
    )
    tracker = progress.stage("report", experiment.name, 1, f"{len(files)} tables")
    out = experiment / "report.html"
    _, redone = _make_unless_current(
        Manifest(experiment),
        tracker,
        "report",
        out,
        wanted,
        "writing",
        lambda: write_report(experiment, joint_names=env_joint_names, runs=runs).path,
        lambda: sorted(p for p in (experiment / "figures").glob("*") if p.is_file()),
    )
    progress.emit_line("report", experiment.name, f"open {out}")
    return out, redone
