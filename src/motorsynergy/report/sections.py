"""The report's tables and run sections: per-run metrics, the across-seed summary, videos, each run's
configuration and provenance, and what is missing."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path

from motorsynergy.errors import MotorsynergyError
from motorsynergy.plots.data import Run, read_table
from motorsynergy.report import html
from motorsynergy.report.page import Page, ReportResult

__all__ = ["missing_section", "run_table", "runs_section", "summary_table", "videos"]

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


def run_table(page: Page, runs: Sequence[Run]) -> None:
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


def summary_table(page: Page, root: Path) -> None:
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


def videos(page: Page, runs: Sequence[Run]) -> None:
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


def runs_section(page: Page, runs: Sequence[Run]) -> None:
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


def missing_section(result: ReportResult) -> str:
    if not result.missing:
        return '<h2 id="missing">What is missing</h2>' + html.paragraph(
            "Nothing: every figure and table was made."
        )
    items = "".join(f"<li>{html.esc(m)}</li>" for m in result.missing)
    return f'<h2 id="missing">What is missing</h2><ul class="missing">{items}</ul>'
