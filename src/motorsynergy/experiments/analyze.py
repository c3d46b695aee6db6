"""The analyze and summarize stages, redone only when their inputs or settings changed.

``analyze``: ``<run>/synergy.csv`` from every ``rollouts/*.npz`` of the run with the
run's analysis settings (``run.json``'s ``analysis_agent`` row of
:func:`motorsynergy.synergy.settings.analysis_settings`, plus per-experiment
overrides), through :func:`motorsynergy.synergy.analyze_run`. Its fingerprint is
the settings and the digest of every rollout file, so a re-collected checkpoint
or a changed setting redoes it, and nothing else does.

``summarize``: per-run and across-run summaries of an experiment through
:func:`motorsynergy.synergy.summarize_experiment`; fingerprint = the digests of
every ``synergy.csv`` under the experiment.

A stage is skipped only when *every* file it writes is present with the checksum recorded
when it was written: ``synergy.csv`` and ``synergy_long.csv``; ``summary.csv``,
``summary_long.csv`` and each ``summary/<env-id>/{process_all_surface,final_summary}.csv``.
The analyze stage locks the run folder, the summarize stage the experiment folder.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import time
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.collect import run_label
from motorsynergy.experiments.manifest import Manifest, file_digest, fingerprint
from motorsynergy.experiments.progress import Progress, _Tracker
from motorsynergy.fileio import folder_lock
from motorsynergy.rundata import read_run_json

__all__ = ["analyze_run_stage", "check_window_fits", "nan_checkpoints", "one_line_warnings",
           "resolve_agent_settings", "resolve_settings", "summarize_stage"]

#: Gymnasium ids without ``task_info`` whose body matches a reference agent's analysis settings.
GYMNASIUM_AGENTS = {"HalfCheetah-v4": "HC", "HalfCheetah-v5": "HC"}


def resolve_settings(
    run: str | os.PathLike[str], agent: str | None = None, overrides: Mapping[str, Any] | None = None
) -> Any:
    """The analysis settings of a run: ``agent`` or ``run.json``'s ``analysis_agent``, then ``overrides``."""

    run = Path(run)
    meta = read_run_json(run)
    agent = agent or meta.get("analysis_agent") or GYMNASIUM_AGENTS.get(str(meta.get("env_id")))
    if not agent:
        raise MotorsynergyError(
            f"run.json names no analysis_agent for env {meta.get('env_id')!r}",
            where=str(run / "run.json"),
            fix="pass the reference agent whose settings to use, e.g. --analysis-agent HC",
        )
    return resolve_agent_settings(agent, overrides)


def resolve_agent_settings(agent: str, overrides: Mapping[str, Any] | None = None) -> Any:
    """``analysis_settings(agent)`` changed by ``overrides`` (JSON lists become tuples)."""
    from motorsynergy.synergy.settings import analysis_settings

    changes = {k: tuple(v) if isinstance(v, list) else v for k, v in dict(overrides or {}).items()}
    return analysis_settings(agent, **changes)


def nan_checkpoints(table: str | os.PathLike[str]) -> list[str]:
    """The ``Checkpoint`` entries of a ``synergy.csv`` whose areas are NaN."""
    from motorsynergy.synergy.tables import read_csv

    bad = []
    for row in read_csv(Path(table)):
        values = [row.get("Surface Area", ""), row.get("Spatial area", "")]
        if any(_is_nan(v) for v in values):
            bad.append(str(row.get("Checkpoint", "?")))
    return bad


def _is_nan(text: str) -> bool:
    try:
        return math.isnan(float(text))
    except (TypeError, ValueError):
        return False


@contextlib.contextmanager
def one_line_warnings(report: Callable[[str], None], where: str,
                      tables: Callable[[], list[Path]] | None = None) -> Iterator[None]:
    """Turn the analysis' numerical ``RuntimeWarning`` s into one line for ``report`` (what and where).

    Constant actions (a policy stuck at the bounds) leave nothing to decompose; numpy then warns
    once per checkpoint and file. Here those warnings are caught and summarised: how many, the
    distinct messages, and (``tables()``: the ``synergy.csv`` files written) the checkpoints whose
    areas are NaN. Other warning categories pass through unchanged.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        yield
    runtime = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    for w in caught:
        if not issubclass(w.category, RuntimeWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if not runtime:
        return
    messages = list(dict.fromkeys(str(w.message).split(": ", 1)[-1] for w in runtime))
    nan = [f"{p.parent.name if p.name == 'synergy.csv' else p.name}: {', '.join(c)}"
           for p in (tables() if tables else []) if p.is_file() and (c := nan_checkpoints(p))]
    line = (f"{len(runtime)} numerical warning(s) in the analysis of {where}"
            + (f"; NaN areas at checkpoints {'; '.join(nan)}" if nan else "")
            + f" (constant actions leave nothing to decompose). numpy said: {messages[0]}"
            + (f" (+{len(messages) - 1} other messages)" if len(messages) > 1 else ""))
    report(line)


def check_window_fits(settings: Any, n_steps: int, *, where: str = "analysis settings") -> None:
    """Refuse settings whose window needs more than ``n_steps`` steps per rollout.

    Fixed window: ``start + length <= n_steps``. Distance window: at least one step after
    ``start`` (``start + 2 <= n_steps``; the window then grows until the distance is covered).
    """
    if settings.window == "fixed":
        need = int(settings.start) + int(settings.length)
        shape = f"[{settings.start}, {need})"
    else:
        need = int(settings.start) + 2
        shape = f"the distance window from step {settings.start}"
    if need > int(n_steps):
        raise MotorsynergyError(
            f"the analysis window {shape} of agent {settings.agent!r} needs rollouts of at least {need} steps, "
            f"but {n_steps} steps per rollout are collected",
            where=where,
            fix=f"collect longer rollouts (--steps {need}), or choose a window that fits, e.g. "
            f"--analysis '{{\"window\": \"fixed\", \"start\": 0, \"length\": {max(1, int(n_steps))}, "
            f"\"desired_dist\": null, \"x_speed_index\": null}}'",
        )


def _settings_dict(settings: Any) -> Any:
    return dataclasses.asdict(settings) if dataclasses.is_dataclass(settings) else repr(settings)


def analyze_run_stage(
    run: str | os.PathLike[str],
    *,
    agent: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
) -> tuple[Path, bool]:
    """Write ``<run>/synergy.csv`` unless a current one exists; return ``(path, redone)``."""
    from motorsynergy.synergy import analyze_run

    run = Path(run)
    progress = progress or Progress()
    settings = resolve_settings(run, agent, overrides)
    files = sorted((run / "rollouts").glob("*.npz"))
    if not files:
        raise MotorsynergyError(
            "no rollout files to analyse", where=str(run / "rollouts"), fix="collect the run first"
        )
    wanted = fingerprint("synergy", _settings_dict(settings), [(f.name, file_digest(f)) for f in files])
    out = run / "synergy.csv"
    with folder_lock(run, what=f"run {run}"), one_line_warnings(
            lambda line: progress.emit_line("analyze", run_label(run), line), run_label(run), lambda: [out]):
        manifest = Manifest(run)
        tracker = progress.stage("analyze", run_label(run), 1,
                                 f"{len(files)} rollout files, agent {settings.agent}")
        return _make_unless_current(
            manifest, tracker, "synergy", out, wanted, "analysing",
            lambda: Path(analyze_run(run, settings)), lambda: [run / "synergy_long.csv"], rollouts=len(files),
        )


def summarize_stage(experiment: str | os.PathLike[str], *, progress: Progress | None = None,
                    runs: Sequence[Path] | None = None) -> tuple[Any, bool]:
    """Summarise every analysed run of ``experiment`` unless the summary is current; return ``(paths, redone)``.

    ``runs``: only these run folders (a plan's at its scale); other folders are named in a note and left out.
    """
    from motorsynergy.synergy import summarize_experiment
    from motorsynergy.synergy.analysis import find_runs
    from motorsynergy.synergy.summary import select_runs

    experiment = Path(experiment)
    progress = progress or Progress()
    if runs is None:
        tables = sorted(experiment.rglob("synergy.csv"))
    else:
        kept, _ = select_runs(find_runs(experiment), runs)
        tables = sorted(r / "synergy.csv" for r in kept if (r / "synergy.csv").is_file())
    if not tables:
        raise MotorsynergyError(
            "no synergy.csv under this experiment", where=str(experiment), fix="analyse its runs first"
        )
    from motorsynergy.synergy.summary import RUN_COLUMNS, SUMMARY_COLUMNS

    # the tables' columns are part of what a summary is made from: a version that renames one redoes it
    wanted = fingerprint("summary", [(p.relative_to(experiment).as_posix(), file_digest(p)) for p in tables],
                         list(SUMMARY_COLUMNS), list(RUN_COLUMNS))
    out = experiment / "summary.csv"

    def side_outputs() -> list[Path]:
        return [experiment / "summary_long.csv",
                *sorted(experiment.glob("summary/*/process_all_surface.csv")),
                *sorted(experiment.glob("summary/*/final_summary.csv"))]

    with folder_lock(experiment, what=f"experiment {experiment}"):
        manifest = Manifest(experiment)
        tracker = progress.stage("summarize", experiment.name, 1, f"{len(tables)} runs")
        return _make_unless_current(
            manifest, tracker, "summary", out, wanted, "summarising",
            lambda: _summarize_with_notes(lambda e: summarize_experiment(e, runs=runs), experiment, progress),
            side_outputs,
            runs=len(tables),
        )


def _summarize_with_notes(summarize: Callable[[Path], Any], experiment: Path, progress: Progress) -> Any:
    """Run ``summarize(experiment)``, reporting its warnings (too few runs, ...) as progress lines."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        made = summarize(experiment)
    for warning in caught:
        progress.emit_line("summarize", experiment.name, f"note: {warning.message}")
    return made


def _make_unless_current(
    manifest: Manifest,
    tracker: _Tracker,
    kind: str,
    out: Path,
    wanted: str,
    verb: str,
    make: Callable[[], Any],
    side_outputs: Callable[[], list[Path]],
    **record: Any,
) -> tuple[Any, bool]:
    """Skip ``out`` when its manifest record is current; else say why, ``make()`` it and record it.

    ``side_outputs()`` lists the other files ``make`` writes; their checksums are recorded too, and a
    missing or changed one redoes the stage like a bad ``out`` does.
    Returns ``(out, False)`` when skipped, ``(what make returned, True)`` when redone.
    """
    reason = manifest.is_current(kind, out.name, out, wanted)
    if reason is None and "side_outputs" not in (manifest.entry(kind, out.name) or {}):
        reason = "recorded without its side outputs (an older version)"
    if reason is None:
        tracker.skip(out.name)
        tracker.finish()
        return out, False
    if reason != "missing":
        tracker.redo(f"{out.name} is {reason}; {verb} again")
    started = time.perf_counter()
    made = make()
    manifest.record(kind, out.name, out, wanted, side_outputs=side_outputs(), **record)
    tracker.done_item(out.name, time.perf_counter() - started)
    tracker.finish()
    return made, True
