"""``report.html`` of one experiment: every figure, the metric tables, each run's configuration and provenance.

What goes on the page, in order:

1. what is missing (no runs, runs not analysed, a single checkpoint, one seed, NaN areas, no
   progress.csv, no rollouts for the similarity figure), so an incomplete experiment still gives a
   page that says what to run next;
2. the figures over groups (one group per env id, split by algorithm), then the figures of one
   run per env id and algorithm (the lowest seed) at its last checkpoint, each with a caption saying
   what it shows and any notes of the figure function; each figure is embedded (SVG by default) and
   written beside the page under ``figures/`` so it can be reused in a paper;
3. the metric tables: per run (FSA, DSA, ASA, FP, FPI, FE, correlations) and across seeds
   (``summary.csv``);
4. videos of the last checkpoint where ``videos/<epoch:06d>.mp4|.gif`` exists (linked, not embedded);
5. per run: status, timings, the configuration and versions of ``run.json``.

The report only assembles: figures come from :mod:`motorsynergy.plots`, numbers from the tables.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import atomic_write_text
from motorsynergy.plots.data import Group, Run, find_run_dirs, series_of
from motorsynergy.plots.kinds import KINDS, draw, report_kinds
from motorsynergy.report import html
from motorsynergy.report.page import Page, ReportResult
from motorsynergy.report.sections import missing_section, run_table, runs_section, summary_table, videos

__all__ = ["ReportResult", "write_report"]


def _analysed(runs: Sequence[Run], page: Page) -> list[Run]:
    ok = []
    for run in runs:
        try:
            table = run.synergy
        except MotorsynergyError as exc:
            page.missing(f"{run.label} is not analysed: {exc}")
            continue
        n = table["epoch"].size
        if n == 0:
            page.missing(f"{run.label}: synergy.csv has no rows; run `motorsynergy analyze {run.path}`.")
            continue
        if n == 1:
            page.missing(
                f"{run.label} has a single checkpoint: DSA and ASA are 0 and curves over training are "
                "single points; collect more checkpoints (`motorsynergy collect --every K`)."
            )
        bad = int((~np.isfinite(table["Surface Area"])).sum() + (~np.isfinite(table["Spatial area"])).sum())
        if bad:
            page.missing(
                f"{run.label}: {bad} synergy area value(s) are NaN (constant joints in the window?); "
                "they are left out of the figures."
            )
        ok.append(run)
    return ok


def _groups(runs: Sequence[Run]) -> list[Group]:
    by_env: dict[str, list[Run]] = {}
    for run in runs:
        by_env.setdefault(run.env_id, []).append(run)
    return [Group(env, tuple(rs)) for env, rs in by_env.items()]


def write_report(
    experiment_dir: str | os.PathLike[str],
    *,
    out: str | os.PathLike[str] | None = None,
    formats: Sequence[str] = ("svg",),
    kinds: Sequence[str] | None = None,
    joint_names: Callable[[str, Any], Sequence[str] | None] | None = None,
    runs: Sequence[str | os.PathLike[str]] | None = None,
) -> ReportResult:
    """Write ``<experiment>/report.html`` (or ``out``) and ``figures/``; return what is on the page.

    ``formats``: the files written per figure under ``figures/`` (``svg``, ``png``, ``pdf``); the first
    ``svg`` or ``png`` is embedded in the page (SVG by default: one render per figure, sharp in print).
    ``kinds``: draw only these figure kinds (default: all). ``joint_names(env_id, env_kwargs)``
    gives the joint labels of one-run figures (default ``joint 1..D``). Never fails on incomplete data: what
    cannot be drawn is listed under "What is missing" with the command that makes it. Raises only
    when the folder does not exist or an argument is wrong. ``runs``: only these run folders (a plan's);
    any other run folder found is named under "What is missing" and left out.
    """
    started = time.perf_counter()
    root = Path(experiment_dir)
    if not root.is_dir():
        raise MotorsynergyError("experiment folder not found", where=str(root), fix="pass results/<experiment>")
    out_path = Path(out) if out else root / "report.html"
    page = Page(out_path.parent, out_path.parent / "figures", _check_formats(formats))
    page.result.path = out_path
    wanted = _check_kinds(kinds)
    loaded = _load_runs(page, root, runs)
    analysed = _analysed(loaded, page)
    groups = _groups(analysed)
    for series in series_of(groups):
        if len(series.runs) == 1:
            page.missing(
                f"{series.label} has one seed: no ± std bands or error bars; train more seeds "
                "(--seeds 1 2 3) for spread."
            )
    if analysed:
        _figures(page, loaded, analysed, wanted, joint_names)
        page.body.append('<h2 id="tables">Metric tables</h2>')
        run_table(page, analysed)
        summary_table(page, root)
    videos(page, loaded)
    if loaded:
        runs_section(page, loaded)
    page.result.seconds = time.perf_counter() - started
    from motorsynergy import __version__

    header = [
        f"<h1>motorsynergy report: {html.esc(root.name)}</h1>",
        html.paragraph(
            f"{len(loaded)} run(s), {len(analysed)} analysed, {len(groups)} env id(s); folder "
            f"{root.resolve()}; made by motorsynergy {__version__} on "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
            "muted",
        ),
        '<nav class="noprint"><ol><li><a href="#missing">What is missing</a></li>'
        '<li><a href="#figures">Figures</a></li><li><a href="#checkpoint">One checkpoint</a></li>'
        '<li><a href="#tables">Tables</a></li><li><a href="#videos">Videos</a></li>'
        '<li><a href="#runs">Runs</a></li></ol></nav>',
        missing_section(page.result),
    ]
    atomic_write_text(out_path, html.page(f"motorsynergy report: {root.name}", header + page.body))
    return page.result


def _check_formats(formats: Sequence[str]) -> list[str]:
    """The figure formats with the embedded one (the first SVG or PNG) first."""
    formats = [f.lower().lstrip(".") for f in formats]
    embeddable = [f for f in formats if f in ("svg", "png")]
    if not embeddable or any(f not in ("svg", "png", "pdf") for f in formats):
        raise MotorsynergyError(f"figure formats {formats}", where="formats", fix="use svg and/or png (and pdf)")
    return [embeddable[0], *[f for f in formats if f != embeddable[0]]]


def _check_kinds(kinds: Sequence[str] | None) -> set[str]:
    """The names of the kinds to draw (default: every kind)."""
    unknown = sorted(set(kinds or ()) - {k.name for k in KINDS})
    if unknown:
        raise MotorsynergyError(
            f"unknown figure kind(s) {unknown}", where="kinds", fix="`motorsynergy plot --list` names every kind"
        )
    return set(kinds) if kinds is not None else {k.name for k in KINDS}


def _load_runs(page: Page, root: Path, runs: Sequence[str | os.PathLike[str]] | None) -> list[Run]:
    """The run folders under ``root`` (only ``runs`` if given); the others and corrupt ones are named."""
    from motorsynergy.synergy.summary import left_out_note, select_runs

    folders, extra = select_runs(find_run_dirs(root), [Path(r) for r in runs] if runs is not None else None)
    if extra:
        page.missing(left_out_note(extra, root))
    loaded = []
    for folder in folders:
        try:
            loaded.append(Run.load(folder))
        except MotorsynergyError as exc:  # a corrupt run.json: say so, report the others
            page.missing(f"{folder} is left out: {exc}")
    if not loaded:
        page.missing(
            f"No runs (folders <env-id>/<algo>/seed-<k> with a run.json) under {root}: run "
            f"`motorsynergy run --env ID --epochs E --checkpoint-every K --experiment {root.name}`."
        )
    return loaded


def _figures(page: Page, runs: Sequence[Run], analysed: Sequence[Run], wanted: set[str],
             joint_names: Callable[[str, Any], Sequence[str] | None] | None) -> None:
    """The figures over groups (each from the runs that have what it needs), then one run's last checkpoint."""
    groups = _groups(analysed)
    no_progress = [r for r in runs if not (r.path / "progress.csv").is_file()]
    if no_progress:
        page.missing(
            f"{len(no_progress)} run(s) have no progress.csv (imported runs?): no training curves for them."
        )
    no_rollouts = [r for r in analysed if not r.rollout_epochs()]
    wants_rollouts = any(k.needs == "rollouts" and k.name in wanted for k in KINDS)
    if no_rollouts and wants_rollouts and len(no_rollouts) < len(analysed):
        page.missing(
            f"{len(no_rollouts)} run(s) have no rollout files (rollouts/<epoch>.npz): no synergy similarity "
            "for them (`motorsynergy collect RUN` writes them)."
        )
    page.body.append('<h2 id="figures">Figures over training and across groups</h2>')
    having = {"": groups, "progress": _groups([r for r in analysed if r not in no_progress]),
              "rollouts": _groups([r for r in analysed if r not in no_rollouts])}
    for kind in [k for k in report_kinds("groups") if k.name in wanted]:
        target = having[kind.needs]
        if not target:
            page.missing(
                f"Figure {kind.name} not drawn: no run has a progress.csv."
                if kind.needs == "progress"
                else f"Figure {kind.name} not drawn: no run has rollout files (rollouts/<epoch>.npz); "
                "`motorsynergy collect RUN` writes them."
            )
            continue
        page.add_figure(kind, lambda kind=kind, target=target: draw(kind, target))
    page.body.append('<h2 id="checkpoint">Synergies of one run, last checkpoint</h2>')
    for series in series_of(groups):
        run = min(series.runs, key=lambda r: (len(r.seed), r.seed))
        names = joint_names(run.env_id, run.meta.get("env_kwargs")) if joint_names else None
        for kind in [k for k in report_kinds("run") if k.name in wanted]:
            options = {"joint_names": names} if names and kind.joint_labels else {}
            page.add_figure(
                kind,
                lambda kind=kind, run=run, options=options: draw(kind, run, **options),
                suffix=run.label,
                title=f"{kind.summary}: {run.label}",
            )
