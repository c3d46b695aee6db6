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

import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import atomic_write_text
from motorsynergy.plots.data import Group, Run, find_run_dirs, read_table, series_of
from motorsynergy.plots.kinds import KINDS, Kind, draw
from motorsynergy.report import html

__all__ = ["ReportResult", "write_report"]

#: Figures over all groups, in page order.
GROUP_KINDS = (
    "returns",
    "development",
    "learning-curves",
    "energy",
    "stopping",
    "similarity",
    "synergy-bars",
    "performance-bars",
    "asa-vs-p",
    "p-vs-asa",
)
#: Figures of one run's last checkpoint, in page order.
RUN_KINDS = ("r2-curves", "spatial-components", "spatiotemporal-components", "activations", "reconstruction")
#: One-run figures that label joints.
_NAMED_JOINTS = ("spatial-components", "spatiotemporal-components", "reconstruction")
#: Per-run metric columns shown in the table (names of ``summary/<env>/process_all_surface.csv``).
RUN_METRICS = ("FSA", "DSA", "ASA", "FP", "FPI", "FE", "Corr SA_P", "Corr SA_E")
#: Across-seed columns of ``summary.csv`` shown in the table.
SUMMARY_COLUMNS = (
    "FSA mean",
    "FSA std",
    "DSA mean",
    "ASA mean",
    "ASA std",
    "FP mean",
    "FP std",
    "FPI mean",
    "FE mean",
    "corr SA_P mean",
    "corr SA_E mean",
)


@dataclass
class ReportResult:
    """What :func:`write_report` wrote."""

    path: Path
    figures: list[str] = field(default_factory=list)
    """Ids of the figures on the page (``<kind>`` or ``<kind>--<run label>``)."""
    tables: list[str] = field(default_factory=list)
    """Ids of the tables on the page."""
    missing: list[str] = field(default_factory=list)
    """Sentences of the "what is missing" section."""
    seconds: float = 0.0


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in text).strip("-")


class _Page:
    """Collects the body of the page and the ids of what it holds."""

    def __init__(self, root: Path, figures_dir: Path, formats: Sequence[str]) -> None:
        self.root, self.figures_dir, self.formats = root, figures_dir, tuple(formats)
        self.body: list[str] = []
        self.result = ReportResult(root / "report.html")

    def missing(self, text: str) -> None:
        if text not in self.result.missing:
            self.result.missing.append(text)

    def add_figure(self, kind: Kind, make: Callable[[], Any], *, suffix: str = "", title: str = "") -> None:
        from motorsynergy.plots.notes import figure_notes
        from motorsynergy.plots.style import write_formats

        ident = kind.name + (f"--{_slug(suffix)}" if suffix else "")
        try:
            fig = make()
        except MotorsynergyError as exc:
            self.missing(f"Figure {ident} not drawn: {exc}")
            return
        paths = write_formats(fig, self.figures_dir / ident, self.formats, dpi=150)
        embedded = paths[0]  # the first format is the one embedded
        mime = "image/svg+xml" if embedded.suffix == ".svg" else f"image/{embedded.suffix[1:]}"
        links = {p.suffix[1:].upper(): os.path.relpath(p, self.root) for p in paths}
        heading = f"<h3>{html.esc(title or kind.summary)}</h3>"
        self.body.append(
            heading
            + html.figure(
                embedded.read_bytes(),
                mime=mime,
                alt=f"{kind.name} {suffix}",
                caption=kind.caption,
                notes=figure_notes(fig),
                links=links,
                ident=ident,
            )
        )
        self.result.figures.append(ident)
        fig.clear()

    def add_table(self, ident: str, header: Sequence[str], rows: Sequence[Sequence[Any]], caption: str) -> None:
        self.body.append(html.table(header, rows, caption=caption, ident=ident))
        self.result.tables.append(ident)


def _analysed(runs: Sequence[Run], page: _Page) -> list[Run]:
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


def _run_table(page: _Page, runs: Sequence[Run]) -> None:
    from motorsynergy.plots.summary import run_metrics

    rows = []
    for run in runs:
        metrics = run_metrics(run)
        table = run.synergy
        rows.append(
            [
                run.label,
                int(table["epoch"].size),
                float(table["env_steps"][-1]),
                *[metrics[m] for m in RUN_METRICS],
            ]
        )
    page.add_table(
        "table-runs",
        ["run", "checkpoints", "last env steps", *RUN_METRICS],
        rows,
        "Per run (training order): FSA = final SA, DSA = final − first, ASA = max − min over "
        "checkpoints, the final P, PI, E, and Pearson correlations of SA with P and E over checkpoints.",
    )


def _summary_table(page: _Page, root: Path) -> None:
    path = root / "summary.csv"
    if not path.is_file():
        page.missing(f"No summary.csv: run `motorsynergy summarize {root}` for the across-seed table.")
        return
    try:
        table = read_table(path, ("env_id", "algorithm"))
    except MotorsynergyError as exc:
        page.missing(str(exc))
        return
    columns = [c for c in SUMMARY_COLUMNS if c in table and c not in ("env_id", "algorithm")]  # in the label
    rows = []
    for i in range(table["env_id"].size):
        values = [table[c][i] for c in columns]
        if all(isinstance(v, float) and math.isnan(v) for v in values):
            continue  # an algorithm row with no runs (summary.csv always lists SAC and TD3)
        rows.append([f"{table['env_id'][i]} {table['algorithm'][i]}", *values])
    page.add_table(
        "table-summary",
        ["env id, algorithm", *columns],
        rows,
        "Across seeds (summary.csv): mean and population std of the per-run metrics, and the mean "
        "of the per-run correlations.",
    )


def _videos(page: _Page, runs: Sequence[Run]) -> None:
    items = []
    for run in runs:
        videos = run.videos()
        if not videos:
            continue
        last = videos[-1]
        href = os.path.relpath(last, page.root)
        if last.suffix.lower() == ".gif":
            media = f'<img class="gif" src="{html.esc(href)}" alt="policy of {html.esc(run.label)}">'
        else:
            media = f'<video controls preload="none" src="{html.esc(href)}"></video>'
        items.append(
            f"<h3>{html.esc(run.label)}, epoch {int(last.stem)}</h3>{media}"
            f'<p><a href="{html.esc(href)}">{html.esc(href)}</a></p>'
        )
    if items:
        page.body.append('<h2 id="videos">Videos of the last checkpoint</h2>' + "".join(items))
    else:
        page.body.append(
            '<h2 id="videos">Videos</h2>'
            + html.paragraph(
                "No videos (videos/<epoch>.mp4 or .gif in a run folder); `motorsynergy play RUN -o "
                "RUN/videos/<epoch>.mp4` makes one.",
                "muted",
            )
        )


_PROVENANCE = (
    "status",
    "seed",
    "epoch",
    "env_steps",
    "wall_time_s",
    "started_at",
    "updated_at",
    "legacy_source",
    "resumed_from_epoch",
    "error",
)


def _runs_section(page: _Page, runs: Sequence[Run]) -> None:
    page.body.append('<h2 id="runs">Runs: configuration, versions, provenance</h2>')
    versions: dict[str, set[str]] = {}
    rows = []
    for run in runs:
        meta = dict(run.meta)
        rows.append(
            [run.label, *[meta.get(k, "") if not isinstance(meta.get(k), float) else meta[k] for k in _PROVENANCE]]
        )
        for name, value in (meta.get("versions") or {}).items():
            versions.setdefault(name, set()).add(str(value))
    page.add_table(
        "table-provenance",
        ["run", *_PROVENANCE],
        rows,
        "From each run.json: how far training got, when, and how long it took.",
    )
    if versions:
        page.add_table(
            "table-versions",
            ["package", "version(s)"],
            [[name, ", ".join(sorted(v))] for name, v in sorted(versions.items())],
            "Versions recorded in run.json (several values: the runs differ).",
        )
    else:
        page.missing("No versions recorded in run.json (imported runs record only motorsynergy_version).")
    for run in runs:
        text = json.dumps(
            {k: v for k, v in run.meta.items() if k != "versions"}, indent=2, sort_keys=True, default=str
        )
        page.body.append(html.details(f"{run.label}: run.json", f"<pre>{html.esc(text)}</pre>"))


def _missing_section(result: ReportResult) -> str:
    if not result.missing:
        return '<h2 id="missing">What is missing</h2>' + html.paragraph(
            "Nothing: every figure and table was made."
        )
    items = "".join(f"<li>{html.esc(m)}</li>" for m in result.missing)
    return f'<h2 id="missing">What is missing</h2><ul class="missing">{items}</ul>'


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
    formats = [f.lower().lstrip(".") for f in formats]
    embeddable = [f for f in formats if f in ("svg", "png")]
    if not embeddable or any(f not in ("svg", "png", "pdf") for f in formats):
        raise MotorsynergyError(f"figure formats {formats}", where="formats", fix="use svg and/or png (and pdf)")
    formats = [embeddable[0], *[f for f in formats if f != embeddable[0]]]
    unknown = sorted(set(kinds or ()) - {k.name for k in KINDS})
    if unknown:
        raise MotorsynergyError(
            f"unknown figure kind(s) {unknown}", where="kinds", fix="`motorsynergy plot --list` names every kind"
        )
    wanted = set(kinds) if kinds is not None else {k.name for k in KINDS}
    page = _Page(out_path.parent, out_path.parent / "figures", formats)
    page.result.path = out_path
    from motorsynergy.synergy.summary import left_out_note, select_runs

    folders, extra = select_runs(find_run_dirs(root), [Path(r) for r in runs] if runs is not None else None)
    if extra:
        page.missing(left_out_note(extra, root))
    runs = []
    for folder in folders:
        try:
            runs.append(Run.load(folder))
        except MotorsynergyError as exc:  # a corrupt run.json: say so, report the others
            page.missing(f"{folder} is left out: {exc}")
    if not runs:
        page.missing(
            f"No runs (folders <env-id>/<algo>/seed-<k> with a run.json) under {root}: run "
            f"`motorsynergy run --env ID --epochs E --checkpoint-every K --experiment {root.name}`."
        )
    analysed = _analysed(runs, page)
    groups = _groups(analysed)
    for series in series_of(groups):
        if len(series.runs) == 1:
            page.missing(
                f"{series.label} has one seed: no ± std bands or error bars; train more seeds "
                "(--seeds 1 2 3) for spread."
            )
    no_progress = [r for r in runs if not (r.path / "progress.csv").is_file()]
    if no_progress:
        page.missing(
            f"{len(no_progress)} run(s) have no progress.csv (imported runs?): no training curves for them."
        )

    no_rollouts = [r for r in analysed if not r.rollout_epochs()]
    if no_rollouts and "similarity" in wanted and len(no_rollouts) < len(analysed):
        page.missing(
            f"{len(no_rollouts)} run(s) have no rollout files (rollouts/<epoch>.npz): no synergy similarity "
            "for them (`motorsynergy collect RUN` writes them)."
        )
    if analysed:
        page.body.append('<h2 id="figures">Figures over training and across groups</h2>')
        with_progress = _groups([r for r in analysed if r not in no_progress])
        with_rollouts = _groups([r for r in analysed if r not in no_rollouts])
        for name in [k for k in GROUP_KINDS if k in wanted]:
            kind = next(k for k in KINDS if k.name == name)
            target = {"returns": with_progress, "similarity": with_rollouts}.get(name, groups)
            if not target:
                page.missing(
                    f"Figure {name} not drawn: no run has a progress.csv."
                    if name == "returns"
                    else f"Figure {name} not drawn: no run has rollout files (rollouts/<epoch>.npz); "
                    "`motorsynergy collect RUN` writes them."
                )
                continue
            page.add_figure(kind, lambda kind=kind, target=target: draw(kind, target))
        page.body.append('<h2 id="checkpoint">Synergies of one run, last checkpoint</h2>')
        for series in series_of(groups):
            run = min(series.runs, key=lambda r: (len(r.seed), r.seed))
            names = joint_names(run.env_id, run.meta.get("env_kwargs")) if joint_names else None
            for name in [k for k in RUN_KINDS if k in wanted]:
                kind = next(k for k in KINDS if k.name == name)
                options = {"joint_names": names} if names and name in _NAMED_JOINTS else {}
                page.add_figure(
                    kind,
                    lambda kind=kind, run=run, options=options: draw(kind, run, **options),
                    suffix=run.label,
                    title=f"{kind.summary}: {run.label}",
                )
        page.body.append('<h2 id="tables">Metric tables</h2>')
        _run_table(page, analysed)
        _summary_table(page, root)
    _videos(page, runs)
    if runs:
        _runs_section(page, runs)

    page.result.seconds = time.perf_counter() - started
    from motorsynergy import __version__

    header = [
        f"<h1>motorsynergy report: {html.esc(root.name)}</h1>",
        html.paragraph(
            f"{len(runs)} run(s), {len(analysed)} analysed, {len(groups)} env id(s); folder "
            f"{root.resolve()}; made by motorsynergy {__version__} on "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
            "muted",
        ),
        '<nav class="noprint"><ol><li><a href="#missing">What is missing</a></li>'
        '<li><a href="#figures">Figures</a></li><li><a href="#checkpoint">One checkpoint</a></li>'
        '<li><a href="#tables">Tables</a></li><li><a href="#videos">Videos</a></li>'
        '<li><a href="#runs">Runs</a></li></ol></nav>',
        _missing_section(page.result),
    ]
    atomic_write_text(out_path, html.page(f"motorsynergy report: {root.name}", header + page.body))
    return page.result
