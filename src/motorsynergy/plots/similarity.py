r"""Does the same synergy emerge in every seed, and when does it settle? The similarity figure.

For every run the k spatial synergies of each checkpoint (PCA of the applied actions of its first
``n_episodes`` rollout episodes, :func:`motorsynergy.synergy.compare.run_synergy_sets`) are compared with
those of the run's final checkpoint by the matched similarity of ``docs/synergy.md`` (section 18):

.. math:: s(A, B) = \frac1k\sum_i \bigl|\cos(a_i, b_{\pi(i)})\bigr|,

:math:`\pi` the Hungarian matching. The numbers are the ``to-final`` and ``across-runs`` rows of
:func:`motorsynergy.synergy.compare.compare_synergy_sets`, i.e. exactly what ``motorsynergy similarity``
writes to ``similarity.csv``; nothing is matched here. Per series (group and algorithm) k is the
similarity command's default: the smallest k with VAF >= 0.9 at the first seed's final checkpoint.
The shuffled baseline (rows of B permuted at random) is the chance level.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from motorsynergy.errors import MotorsynergyError
from motorsynergy.plots.bands import draw_band, seed_stats
from motorsynergy.plots.data import Group, Run, Series, series_of
from motorsynergy.plots.development import _finish
from motorsynergy.plots.notes import add_note
from motorsynergy.plots.style import COLUMN, PAGE, color, new_figure, shared_legend, styled
from motorsynergy.synergy.compare import compare_synergy_sets, run_synergy_sets

__all__ = ["series_similarity", "similarity_over_training"]


def series_similarity(
    series: Series, *, k: int | None = None, n_episodes: int = 10, n_shuffles: int = 100
) -> tuple[dict[Run, dict[str, np.ndarray]], list[dict[str, float]], int, list[Run]]:
    """The similarity rows of one series' runs: (per run to-final columns, across-seed rows, k, runs left out).

    Per run: ``steps``, ``similarity``, ``baseline_mean``, ``baseline_p95`` in training order (the last
    checkpoint is the final one, similarity 1). Across seeds: one row per pair of seeds (final checkpoints).
    Runs without rollouts are left out (and returned).
    """
    runs, sets, skipped = [], [], []
    for run in series.runs:
        try:
            sets.append(run_synergy_sets(run.path, None, n_episodes=n_episodes))
        except MotorsynergyError:
            skipped.append(run)
            continue
        runs.append(run)
    if not runs:
        return {}, [], 0, skipped
    rows, k_used = compare_synergy_sets(sets, k, n_shuffles=n_shuffles)
    per_run: dict[Run, dict[str, np.ndarray]] = {}
    to_final = [r for r in rows if r["comparison"] == "to-final"]
    for run, group in zip(runs, sets, strict=True):
        label = group[-1].label
        mine = [r for r in to_final if r["a"] == label] or [
            {"epoch_a": group[-1].epoch, "similarity": 1.0, "baseline_mean": np.nan, "baseline_p95": np.nan}
        ]  # a single checkpoint: compare_synergy_sets writes no to-final row; it is its own final
        per_run[run] = {
            "steps": run.env_steps([r["epoch_a"] for r in mine]),
            **{c: np.array([float(r[c]) for r in mine]) for c in ("similarity", "baseline_mean", "baseline_p95")},
        }
    across = [
        {c: float(r[c]) for c in ("similarity", "baseline_mean", "baseline_p95")}
        for r in rows
        if r["comparison"] == "across-runs"
    ]
    return per_run, across, k_used, skipped


@styled
def similarity_over_training(
    groups: Sequence[Group], *, k: int | None = None, n_episodes: int = 10, n_shuffles: int = 100
) -> Figure:
    """Matched similarity of each checkpoint's spatial synergies to the final ones, mean ± std over seeds.

    Left: one line per series against environment steps, its shuffled baseline (mean over seeds) dashed
    in the same colour with a light band up to the baseline's 95th percentile. Right (where a series has
    two or more seeds): the seed-to-seed similarity of the final synergies, mean ± std over pairs of
    seeds (each pair a dot) against the pairs' baseline 95th percentile (dashed tick).
    """
    series = series_of(groups)
    results = [(s, *series_similarity(s, k=k, n_episodes=n_episodes, n_shuffles=n_shuffles)) for s in series]
    drawn = [r for r in results if r[1]]
    if not drawn:
        raise MotorsynergyError(
            "no run has rollout files (rollouts/<epoch>.npz) to compute synergy similarity from",
            where=", ".join(s.label for s in series),
            fix="collect rollouts first (`motorsynergy collect RUN`)",
        )
    with_seeds = [(i, r[0], r[2]) for i, r in enumerate(results) if r[2]]  # (colour, series, pairs)
    n_panels = 2 if with_seeds else 1
    fig, axes = new_figure(n_panels, width=PAGE if n_panels == 2 else COLUMN + 0.6, height=2.5)
    ax = axes[0]
    for i, (s, per_run, _across, k_used, _skipped) in enumerate(results):
        if not per_run:
            continue
        c = color(i)
        draw_band(ax, [(v["steps"], v["similarity"]) for v in per_run.values()], label=f"{s.label}, k={k_used}",
                  color=c)
        steps, base, _, _ = seed_stats([(v["steps"], v["baseline_mean"]) for v in per_run.values()])
        _, p95, _, _ = seed_stats([(v["steps"], v["baseline_p95"]) for v in per_run.values()])
        ax.plot(steps, base, color=c, linestyle="--", linewidth=1.0, label=f"_{s.label}: shuffled baseline")
        ax.fill_between(steps, base, p95, color=c, alpha=0.08, linewidth=0)
    ax.plot([], [], color="grey", linestyle="--", linewidth=1.0, label="shuffled baseline (to 95th pct.)")
    ax.set_ylabel("similarity to final synergies")
    ax.set_title("spatial synergies vs the final checkpoint")
    ax.set_ylim(0.0, 1.05)
    _finish([ax])
    shared_legend(fig, ax, ncols=2)
    if with_seeds:
        bars = axes[1]
        for j, (i, s, across) in enumerate(with_seeds):
            values = np.array([a["similarity"] for a in across])
            p95 = float(np.mean([a["baseline_p95"] for a in across]))
            bars.bar(j, values.mean(), yerr=values.std() if values.size > 1 else None, color=color(i), alpha=0.7,
                     capsize=3, label=s.label)
            bars.plot(np.full(values.size, j), values, "o", color="black", markersize=2.5)
            bars.plot([j - 0.4, j + 0.4], [p95, p95], color="black", linestyle="--", linewidth=1.0)
        from motorsynergy.plots.summary import wrap_label

        bars.set_xticks(range(len(with_seeds)), [wrap_label(s.label, 11) for _, s, _ in with_seeds], fontsize=6)
        bars.set_ylabel("seed-to-seed similarity")
        bars.set_title("final checkpoint, pairs of seeds")
        bars.set_ylim(0.0, 1.05)
    singles = [s.label for s, per_run, *_ in drawn if len(per_run) == 1]
    if singles:
        add_note(fig, f"{len(singles)} series have one seed with rollouts: no band, no seed-to-seed value.")
    skipped = [r.label for *_, left in results for r in left]
    if skipped:
        add_note(fig, f"{len(skipped)} run(s) have no rollout files and are left out ({', '.join(skipped[:3])}).")
    if any(r.steps_assumed for _, per_run, *_ in drawn for r in per_run):
        add_note(fig, "Some runs record no steps per epoch; 1000 env steps per epoch assumed.")
    return fig
