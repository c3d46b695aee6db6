r"""Figures of how synergy, performance and energy develop over training (docs/reference.md, 'Reference plots',
D.1-D.3, D.8-D.11).

Every x axis is environment steps (``progress.csv``'s ``env_steps`` of each checkpoint's epoch; runs
without one assume 1000 steps per epoch, and the figure says so). Lines are the mean over seeds and
bands mean ± std (population) where two or more seeds have a value.

Quantities (per checkpoint, from ``synergy.csv``; formulas in ``docs/synergy.md``):
SA is the spatiotemporal synergy area (``Surface Area``), the spatial area ``Spatial area``; P the
mean return without the energy term, E the mean energy, PI = P / E; the pure variants PP, PPI use
the task term only. The reference's combined index is

.. math:: P\times PI = 0.6\,\frac{P}{\max_c |P_c|} + 0.4\,\frac{PI}{\max_c |PI_c|}

per run over its checkpoints c (the reference divided by max P, which flips the sign of runs whose P
is negative; dividing by max |P| keeps the direction).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib import cm, colors
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from motorsynergy.errors import MotorsynergyError, require_names
from motorsynergy.plots.bands import draw_band
from motorsynergy.plots.data import Group, Run, read_table, series_of
from motorsynergy.plots.notes import add_note
from motorsynergy.plots.style import COLUMN, PAGE, color, format_steps, new_figure, shared_legend, styled

__all__ = [
    "energy_curves",
    "learning_curves",
    "r2_curves",
    "returns_curves",
    "stopping_curves",
    "synergy_development",
]

STEPS = "environment steps"
#: Axis labels with units: P is an episode return (a sum of rewards, in the task's reward units); E is
#: the papers' proxy sum of |a_i| |dtheta_i| over the episode, in rad (the action a is dimensionless);
#: the areas are areas under R² curves (dimensionless).
LABELS = {
    "SA": "spatiotemporal area SA",
    "Spatial area": "spatial area",
    "P": "performance P (return)",
    "PI": "performance-energy PI = P/E (return/rad)",
    "E": "energy E (Σ|a||Δθ|, rad)",
    "PP": "pure performance PP (return)",
    "PPI": "PPI = PP/E (return/rad)",
    "PxPI": "P×PI (0.6 P + 0.4 PI, scaled)",
}


def _column(run: Run, name: str) -> np.ndarray:
    table = run.synergy
    if name == "SA":
        return table["Surface Area"]
    if name == "PxPI":
        p, pi = table["P"], table["PI"]
        with np.errstate(divide="ignore", invalid="ignore"):
            return 0.6 * p / np.nanmax(np.abs(p)) + 0.4 * pi / np.nanmax(np.abs(pi))
    return table[name]


def _common_notes(fig: Figure, runs: Sequence[Run], columns: Sequence[str] = ()) -> None:
    assumed = [r.label for r in runs if r.steps_assumed]
    if assumed:
        add_note(fig, f"{len(assumed)} run(s) record no steps per epoch; 1000 env steps per epoch assumed.")
    singles = [r.label for r in runs if r.synergy["epoch"].size == 1]
    if singles:
        add_note(fig, f"{len(singles)} run(s) have a single checkpoint: a point, not a curve over training.")
    for name in columns:
        bad = sum(int((~np.isfinite(_column(r, name))).sum()) for r in runs)
        if bad:
            add_note(fig, f"{bad} checkpoint value(s) of {name} are NaN or infinite and are left out (gaps).")


def _finish(axes: Sequence[object]) -> None:
    for ax in axes:
        ax.set_xlabel(STEPS)  # type: ignore[attr-defined]
        ax.xaxis.set_major_formatter(FuncFormatter(format_steps))  # type: ignore[attr-defined]


@styled
def r2_curves(run: Run, *, definition: str = "reference") -> Figure:
    """R² versus number of synergies k for every checkpoint of one run, overlaid (D.1, D.2).

    Two panels, spatiotemporal then spatial; colour = training progress (env steps), one colour bar.
    ``definition``: ``"reference"`` (the papers' R², whose areas are in ``synergy.csv``) or ``"vaf"``.
    """
    fig, axes = new_figure(2, width=PAGE, height=2.5)
    all_steps = []
    curves = {}
    for kind in ("spatiotemporal", "spatial"):
        epochs, r2 = run.r2_curves(kind, definition)
        steps = run.env_steps(epochs)
        curves[kind] = (steps, r2)
        all_steps.append(steps)
    steps_all = np.concatenate(all_steps)
    lo, hi = float(steps_all.min()), float(steps_all.max())
    norm = colors.Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1.0)
    cmap = cm.viridis_r  # yellow (early) to dark (final), as the reference
    nan_curves = 0
    for ax, kind in zip(axes, ("spatiotemporal", "spatial"), strict=True):
        steps, r2 = curves[kind]
        k = np.arange(1, r2.shape[1] + 1)
        for step, curve in zip(steps, r2, strict=True):
            if not np.isfinite(curve).any():
                nan_curves += 1
                continue
            ax.plot(k, curve, color=cmap(norm(step)), linewidth=1.0, marker="o", markersize=2)
        if not np.isfinite(r2).any():  # an empty panel would look like a drawing error
            ax.text(0.5, 0.5, "no data\n(every R² is NaN: constant joints)", transform=ax.transAxes,
                    ha="center", va="center", fontsize=7, color="0.4")
        ax.set_title(f"{kind} synergies")
        ax.set_xlabel("number of synergies k")
        ax.set_ylabel("R²" if definition == "reference" else "VAF")
        ax.set_xticks(k)
    mappable = cm.ScalarMappable(norm=norm, cmap=cmap)
    bar = fig.colorbar(mappable, ax=axes, label=STEPS, fraction=0.05, pad=0.02)
    bar.formatter = FuncFormatter(format_steps)
    fig.suptitle(run.label, fontsize=8)
    if nan_curves:
        add_note(fig, f"{nan_curves} curve(s) are all NaN (constant joints) and are not drawn.")
    _common_notes(fig, [run])
    return fig


def _beside(fig: Figure, ax: Any, right: Any, third: Any, gap_points: float = 6.0) -> None:
    """Put ``third``'s spine just outside ``right``'s ticks, tick labels and label, so that none overlap.

    A fixed offset (it was 1.36 axes widths) fits one panel width and one tick-label length only: on a single
    narrow panel the right axis's label sat on the third spine. The offset is measured instead, in points
    from the axes' edge, which a later layout of the figure keeps.
    """
    if not hasattr(fig.canvas, "get_renderer"):  # a bare Figure: measure with Agg (saving picks its own canvas)
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        FigureCanvasAgg(fig)
    renderer = fig.canvas.get_renderer()
    extent = right.yaxis.get_tightbbox(renderer).x1 - ax.get_window_extent(renderer).x1
    third.spines["right"].set_position(("outward", extent * 72.0 / fig.dpi + gap_points))


@styled
def synergy_development(groups: Sequence[Group], *, performance: str = "P") -> Figure:
    """SA with P and PI over training, one panel per series (D.3, D.9): three y axes, mean ± std.

    ``performance="PP"`` draws the pure PP and PPI instead of P and PI.
    """
    series = series_of(groups)
    p_name, pi_name = (performance, f"{performance}I")
    fig, axes = new_figure(len(series), width=min(PAGE, 3.6 * len(series)), height=2.6, ncols=2)
    for ax, s in zip(axes, series, strict=True):
        right = ax.twinx()
        third = ax.twinx()
        for a in (right, third):
            a.spines["right"].set_visible(True)
            a.grid(False)
        lines = [
            draw_band(
                ax, [(r.synergy["env_steps"], _column(r, "SA")) for r in s.runs], label="SA", color=color(2)
            ),
            draw_band(
                right, [(r.synergy["env_steps"], _column(r, p_name)) for r in s.runs], label=p_name, color=color(0)
            ),
            draw_band(
                third,
                [(r.synergy["env_steps"], _column(r, pi_name)) for r in s.runs],
                label=pi_name,
                color=color(1),  # vermillion: far from P's blue
            ),
        ]
        ax.set_ylabel(LABELS["SA"], color=color(2))
        right.set_ylabel(LABELS[p_name], color=color(0))
        third.set_ylabel(f"{pi_name} = {p_name}/E (return/rad)", color=color(1))  # short: the third axis
        _beside(fig, ax, right, third)
        ax.set_title(s.label)
        # below the axes, where it covers no band
        ax.legend(lines, [line.get_label() for line in lines], loc="upper center", bbox_to_anchor=(0.5, -0.22),
                  ncol=3, frameon=False)
        _common_notes(fig, s.runs, ("SA", p_name, pi_name))
    _finish(axes)
    return fig


@styled
def learning_curves(
    groups: Sequence[Group], *, metrics: Sequence[str] = ("SA", "P", "PI", "PxPI"), band: bool = True
) -> Figure:
    """Several series on one axis per metric: SA, P, PI and P×PI over training (D.8), mean ± std.

    ``metrics`` may also name ``"Spatial area"``, ``"E"``, ``"PP"``, ``"PPI"``.
    """
    unknown = [m for m in metrics if m not in LABELS]
    if unknown:
        raise MotorsynergyError(f"unknown metric(s) {unknown}", where="metrics", fix=f"use some of {list(LABELS)}")
    series = series_of(groups)
    fig, axes = new_figure(len(metrics), width=PAGE, height=2.3, ncols=2)
    for ax, metric in zip(axes, metrics, strict=True):
        for i, s in enumerate(series):
            draw_band(
                ax,
                [(r.synergy["env_steps"], _column(r, metric)) for r in s.runs],
                label=s.label,
                color=color(i),
                band=band,
            )
        ax.set_ylabel(LABELS[metric])
    shared_legend(fig, axes[0])
    runs = [r for s in series for r in s.runs]
    _common_notes(fig, runs, [m for m in metrics if m != "PxPI"])
    _finish(axes)
    return fig


def _prefix_metrics(sa: np.ndarray) -> dict[str, np.ndarray]:
    """FSA_c, DSA_c, ASA_c if training had stopped at checkpoint c (D.10), NaN checkpoints skipped."""
    fsa = sa.astype(np.float64)
    finite = np.where(np.isfinite(fsa), fsa, np.nan)
    first = finite[np.isfinite(finite)][0] if np.isfinite(finite).any() else np.nan
    with np.errstate(invalid="ignore"):
        running_max = np.fmax.accumulate(finite)
        running_min = np.fmin.accumulate(finite)
    return {"FSA": fsa, "DSA": fsa - first, "ASA": running_max - running_min}


@styled
def stopping_curves(groups: Sequence[Group]) -> Figure:
    """FSA, DSA and ASA had training stopped at each checkpoint (D.10), mean ± std over seeds.

    For a run with areas SA_1..SA_n: FSA_c = SA_c, DSA_c = SA_c - SA_1, ASA_c = max_{i<=c} SA_i - min_{i<=c} SA_i.
    """
    series = series_of(groups)
    fig, axes = new_figure(3, width=PAGE, height=2.3)
    for i, s in enumerate(series):
        per_run = [(r.synergy["env_steps"], _prefix_metrics(_column(r, "SA"))) for r in s.runs]
        for ax, name in zip(axes, ("FSA", "DSA", "ASA"), strict=True):
            draw_band(ax, [(steps, m[name]) for steps, m in per_run], label=s.label, color=color(i))
    for ax, name in zip(axes, ("FSA", "DSA", "ASA"), strict=True):
        ax.set_ylabel(name)
        ax.set_title(f"{name} if stopped here")
    shared_legend(fig, axes[0])
    _common_notes(fig, [r for s in series for r in s.runs], ("SA",))
    _finish(axes)
    return fig


def _progress_pe(run: Run) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(steps, P, E) per epoch from progress.csv's evaluation columns, or None if it has none.

    P is the papers' (docs/synergy.md, 'Performance and energy'): the summed ``ori_reward`` plus
    ``L * v*`` for a speed task, with v* from run.json's ``target_speed``; a run whose run.json does not
    record it (trained by an older version) cannot give P from progress.csv, so None.
    """
    path = run.path / "progress.csv"
    if not path.is_file() or "target_speed" not in run.meta:
        return None
    table = read_table(path, ("epoch", "env_steps"))
    p, e = table.get("eval/ori_return_mean"), table.get("eval/energy_mean")
    if p is None or e is None or p.dtype == object or not (np.isfinite(p) & np.isfinite(e)).sum() >= 2:
        return None
    speed = float(run.meta.get("target_speed") or 0.0)
    if speed:
        length = table.get("eval/length_mean")
        if length is None or length.dtype == object:
            return None
        p = p + length * speed
    return table["env_steps"], p, e


@styled
def energy_curves(groups: Sequence[Group], *, source: str = "auto") -> Figure:
    """Performance, energy and performance-energy over training (the EMBC paper's D.11), mean ± std.

    ``source``: ``"progress"`` (every epoch's evaluation in ``progress.csv``), ``"synergy"`` (the
    deterministic rollouts of each checkpoint in ``synergy.csv``) or ``"auto"`` (progress when every run
    has evaluation values, else synergy).
    """
    series = series_of(groups)
    runs = [r for s in series for r in s.runs]
    if source not in ("auto", "progress", "synergy"):
        raise MotorsynergyError(f"unknown source {source!r}", where="source", fix="use auto, progress or synergy")
    from_progress = {r: _progress_pe(r) for r in runs} if source != "synergy" else {}
    use_progress = source == "progress" or (
        source == "auto" and all(v is not None for v in from_progress.values())
    )
    if source == "progress" and not all(v is not None for v in from_progress.values()):
        missing = [r.label for r, v in from_progress.items() if v is None]
        raise MotorsynergyError(
            f"progress.csv of {missing[0]} has no evaluation columns eval/ori_return_mean, eval/energy_mean",
            where=str(runs[0].path),
            fix="train with --eval-episodes >= 1 (`motorsynergy train`), or use the checkpoints' rollouts "
            "(source synergy)",
        )
    fig, axes = new_figure(3, width=PAGE, height=2.3)
    for i, s in enumerate(series):
        data = []
        for r in s.runs:
            if use_progress:
                steps, p, e = from_progress[r]  # type: ignore[misc]
            else:
                steps, p, e = r.synergy["env_steps"], r.synergy["P"], r.synergy["E"]
            with np.errstate(divide="ignore", invalid="ignore"):
                data.append((steps, p, e, p / e))
        for ax, j in zip(axes, (1, 2, 3), strict=True):
            draw_band(ax, [(d[0], d[j]) for d in data], label=s.label, color=color(i))
    # short labels: three panels side by side leave little height for a rotated label
    for ax, label in zip(axes, ("performance P (return)", "energy E (rad)", "PI = P/E (return/rad)"), strict=True):
        ax.set_ylabel(label)
    shared_legend(fig, axes[0])
    if use_progress:
        add_note(fig, "From each epoch's evaluation episodes (progress.csv).")
    else:
        add_note(fig, "From the deterministic rollouts of each checkpoint (synergy.csv): " + _no_eval_reason(runs))
    _common_notes(fig, runs)
    _finish(axes)
    return fig


@styled
def _no_eval_reason(runs: Sequence[Run]) -> str:
    """Why progress.csv lacks evaluation values, from what the runs recorded (never a guess)."""
    without = [r for r in runs if (r.meta.get("config") or {}).get("eval_episodes") == 0]
    if without and len(without) == len(runs):
        return "the runs were trained without evaluation episodes (eval_episodes = 0 in their run.json)."
    if without:
        return f"{len(without)} of {len(runs)} runs were trained without evaluation episodes (eval_episodes = 0)."
    older = [r for r in runs if "target_speed" not in r.meta]
    if older:
        return (f"{len(older)} of {len(runs)} runs were trained by an older version whose run.json does not "
                "record the target speed, so progress.csv cannot give the papers' P (sum + L v*) for them.")
    return "progress.csv has no evaluation values for every run."


def returns_curves(groups: Sequence[Group]) -> Figure:
    """Training return per epoch (and evaluation return when recorded) from ``progress.csv``, mean ± std."""
    series = series_of(groups)
    runs = [r for s in series for r in s.runs]
    have_eval = all(
        "eval/return_mean" in r.progress
        and r.progress["eval/return_mean"].dtype != object
        and np.isfinite(r.progress["eval/return_mean"]).any()
        for r in runs
    )
    names = [("train/return", "training return")] + (
        [("eval/return_mean", "evaluation return")] if have_eval else []
    )
    fig, axes = new_figure(len(names), width=PAGE if len(names) > 1 else COLUMN + 0.6, height=2.4)
    for ax, (column, label) in zip(axes, names, strict=True):
        for i, s in enumerate(series):
            curves = []
            for r in s.runs:
                table = r.progress
                require_names([column], list(table), kind="columns", where=str(r.path / "progress.csv"),
                              fix=f"make it again with `motorsynergy train` (run folder {r.path})")
                curves.append((table["env_steps"], table[column]))
            draw_band(ax, curves, label=s.label, color=color(i))
        ax.set_ylabel(label)
    shared_legend(fig, axes[0])
    if not have_eval:
        add_note(fig, "Training return only: " + _no_eval_reason(runs))
    _finish(axes)
    return fig
