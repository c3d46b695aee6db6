"""Figures of the per-run summaries across groups: bar charts (D.6, D.7) and ASA against P, PI, E (D.4, D.5).

D.x labels name the reference's figures (docs/reference.md, 'Reference plots').

Per run (``motorsynergy.synergy.summary.run_summary``, the numbers of ``summary/<env>/process_all_surface.csv``):
FSA = SA of the final checkpoint, DSA = final - first, ASA = max - min over checkpoints; FP, FPI, FE the
final P, PI, E (FPP, FPPI with ``performance="PP"``). Bars and points are the mean over the runs of a
series, error bars their population std.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from motorsynergy.plots.data import Group, Run
from motorsynergy.plots.notes import add_note
from motorsynergy.plots.style import PAGE, color, new_figure, shared_legend, styled
from motorsynergy.synergy.summary import run_summary

__all__ = ["asa_vs_performance", "performance_bars", "run_metrics", "synergy_bars"]

NAMES = {
    "FSA": "final area FSA",
    "DSA": "development DSA",
    "ASA": "range ASA",
    "FP": "final performance FP (return)",
    "FPI": "final FPI = FP/FE (return/rad)",
    "FE": "final energy FE (rad)",
    "FPP": "final pure performance FPP (return)",
    "FPPI": "final FPPI (return/rad)",
}


def run_metrics(run: Run) -> dict[str, float]:
    """FSA, DSA, ASA, FP, FPI, FE, FPP, FPPI and the correlations of one run (training order)."""
    import warnings

    from motorsynergy.synergy.summary import TooFewCheckpointsWarning

    table = run.synergy
    with warnings.catch_warnings():  # the summary stage says it once; a figure just has no such correlation
        warnings.simplefilter("ignore", TooFewCheckpointsWarning)
        row = run_summary(run.label, {k: table[k] for k in ("Surface Area", "P", "PI", "E", "PP", "PPI")})
    return {k: float(v) for k, v in row.items() if k != "Trials"}


def _groups_by_algo(
    groups: Sequence[Group],
) -> tuple[list[str], list[str], dict[tuple[str, str], list[dict[str, float]]]]:
    labels = [g.label for g in groups]
    algos: list[str] = []
    cells: dict[tuple[str, str], list[dict[str, float]]] = {}
    for g in groups:
        for r in g.runs:
            if r.algo not in algos:
                algos.append(r.algo)
            cells.setdefault((g.label, r.algo), []).append(run_metrics(r))
    algos.sort(key=lambda a: (a not in ("SAC", "TD3"), a))
    return labels, algos, cells


def _mean_std(rows: list[dict[str, float]], name: str) -> tuple[float, float, int]:
    values = np.array([r[name] for r in rows], dtype=np.float64)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return float("nan"), float("nan"), 0
    return float(values.mean()), float(values.std()), int(values.size)


def wrap_label(label: str, width: int = 12) -> str:
    """``HalfCheetahHeavy-Energy0-v0`` -> ``HalfCheetah\\nHeavy-\\nEnergy0-v0``: lines of at most about
    ``width`` characters, broken after a hyphen, at a space or between camel-case words, so that group
    labels sit level under their bars without overlapping."""
    import re

    parts = [p for p in re.split(r"(?<=-)|(?<= )|(?<=[a-z])(?=[A-Z])", label) if p]
    lines, line = [], ""
    for part in parts:
        if line and len(line) + len(part) > width:
            lines.append(line.rstrip())
            line = ""
        line += part
    lines.append(line.rstrip())
    return "\n".join(lines)


def _bars(groups: Sequence[Group], metrics: Sequence[str]) -> Figure:
    """One panel per metric, one bar per (group, algorithm): the mean over runs, ± std when there are 2 or
    more runs (no cap for a single run), and "n/a" where no run gives a finite value (never a zero bar)."""
    labels, algos, cells = _groups_by_algo(groups)
    fig, axes = new_figure(len(metrics), width=PAGE, height=2.6)
    width = 0.8 / len(algos)
    x = np.arange(len(labels))
    missing = 0
    for ax, name in zip(axes, metrics, strict=True):
        na_positions = []
        for j, algo in enumerate(algos):
            stats = [_mean_std(cells.get((label, algo), []), name) for label in labels]
            mean = np.array([s[0] for s in stats])
            std = np.array([s[1] if s[2] >= 2 else np.nan for s in stats])
            where = x + (j - (len(algos) - 1) / 2) * width
            finite = np.isfinite(mean)
            missing += int((~finite).sum())
            na_positions += list(where[~finite])
            ax.bar(where[finite], mean[finite], width * 0.92, color=color(j), label=algo)
            spread = finite & np.isfinite(std)
            if spread.any():
                ax.errorbar(where[spread], mean[spread], yerr=std[spread], fmt="none", ecolor="0.15",
                            capsize=2, linewidth=0.8)
        for position in na_positions:
            ax.text(position, 0.0, "n/a", ha="center", va="bottom", fontsize=6, color="0.45",
                    transform=ax.get_xaxis_transform())
        ax.set_xticks(x, [wrap_label(label) for label in labels], fontsize=6.5)
        ax.set_ylabel(NAMES[name])
        ax.grid(axis="x", visible=False)
        if any(np.isfinite(v) for v in ax.get_ylim()):
            ax.axhline(0.0, color="0.3", linewidth=0.5)
    shared_legend(fig, axes[0])  # always: it names the algorithm even when there is one
    if missing:
        add_note(fig, f"{missing} bar(s) have no finite value (no run of that algorithm, or NaN areas): "
                      "marked n/a.")
    one_seed = [label for (label, _), rows in cells.items() if len(rows) == 1]
    if one_seed:
        add_note(fig, f"{len(one_seed)} bar(s) come from a single run: no error bar.")
    return fig


@styled
def synergy_bars(groups: Sequence[Group]) -> Figure:
    """FSA, DSA and ASA per group, one bar per algorithm side by side (D.7), mean ± std over runs."""
    return _bars(groups, ("FSA", "DSA", "ASA"))


@styled
def performance_bars(groups: Sequence[Group], *, performance: str = "P") -> Figure:
    """FP, FPI and FE per group, one bar per algorithm side by side (D.6), mean ± std over runs.

    ``performance="PP"`` shows the pure FPP, FPPI (the reference's choice when a task has a pure term).
    """
    return _bars(groups, (f"F{performance}", f"F{performance}I", "FE"))


@styled
def asa_vs_performance(groups: Sequence[Group], *, swap: bool = False, performance: str = "P") -> Figure:
    """ASA against FP, FPI and FE, one point per group joined by a line per algorithm (D.4; D.5 with ``swap``).

    Not swapped: ASA on y, FP, FPI, FE on x; swapped: the axes exchanged. Error bars on both axes are
    the ± std over the group's runs (none for a group of one run). Each point is labelled with its group.
    """
    labels, algos, cells = _groups_by_algo(groups)
    xs = (f"F{performance}", f"F{performance}I", "FE")
    fig, axes = new_figure(3, width=PAGE, height=2.5)
    # long group names beside the points squeeze the panels and overlap: number the points, key on top
    numbered = max(len(label) for label in labels) > 8
    tag = {label: (str(i + 1) if numbered else label) for i, label in enumerate(labels)}
    if numbered:
        fig.suptitle("   ".join(f"{tag[label]} = {label}" for label in labels), fontsize=6.5)
    for ax, name in zip(axes, xs, strict=True):
        for j, algo in enumerate(algos):
            points = []
            for label in labels:
                rows = cells.get((label, algo), [])
                if rows:
                    points.append((label, _mean_std(rows, name), _mean_std(rows, "ASA")))
            if not points:
                continue
            px = np.array([p[1][0] for p in points])
            ex = np.array([p[1][1] if p[1][2] >= 2 else np.nan for p in points])
            py = np.array([p[2][0] for p in points])
            ey = np.array([p[2][1] if p[2][2] >= 2 else np.nan for p in points])
            if swap:
                px, py, ex, ey = py, px, ey, ex
            ax.errorbar(
                px, py, xerr=ex, yerr=ey, color=color(j), marker="o", markersize=4, capsize=2, label=algo,
                linewidth=1.0, elinewidth=0.7,
            )
            for (label, _, _), xv, yv in zip(points, px, py, strict=True):
                if np.isfinite(xv) and np.isfinite(yv):
                    ax.annotate(tag[label], (xv, yv), textcoords="offset points", xytext=(3, 3), fontsize=6.5)
        if swap:
            ax.set_xlabel(NAMES["ASA"])
            ax.set_ylabel(NAMES[name])
        else:
            ax.set_xlabel(NAMES[name])
            ax.set_ylabel(NAMES["ASA"])
    if len(algos) > 1:
        shared_legend(fig, axes[0])
    if len(labels) < 2:
        add_note(fig, "Only one group: a single point per algorithm, no trend to read.")
    return fig
