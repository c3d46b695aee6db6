"""Per-run and across-run summaries (docs/reference.md, 'Trial and summary statistics') of the synergy tables,
split by algorithm.

Per run, with SA the spatiotemporal area of checkpoint c = 1..n (training order):
``FSA = SA_n``, ``DSA = SA_n - SA_1``, ``ASA = max_c SA_c - min_c SA_c``, the final P, PI, E, PP, PPI,
and the Pearson correlations over checkpoints ``Corr SA_X`` for X in P, PI, E, PP, PPI.
Across the runs of one agent and algorithm: mean and population std (ddof 0) of those, and Pearson
correlations across runs between {FSA, DSA, ASA} and {FP, FPI, FE, FPP, FPPI}. Correlations are
averaged as raw r (no Fisher z), as in the reference. Constant series give NaN correlations.

A correlation *over checkpoints* (``Corr SA_X`` of one run) needs at least
:data:`MIN_CHECKPOINTS_FOR_CORRELATION` (5) checkpoints: through 2 points r is always +-1, through 3 or
4 it is nearly as arbitrary; with fewer it is NaN and a :class:`TooFewCheckpointsWarning` says why.

Correlations *across runs* need at least :data:`MIN_RUNS_FOR_CORRELATION` (3) runs: through two
points any line fits, so r is always +-1 and says nothing. With fewer runs those columns are NaN
and a :class:`TooFewRunsWarning` says why (the pipeline and ``motorsynergy summarize`` print it).
"""

from __future__ import annotations

import os
import warnings
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rundata import read_run_json
from motorsynergy.synergy.analysis import SYNERGY_COLUMNS, find_runs, synergy_csv_path
from motorsynergy.synergy.tables import read_csv, write_csv

__all__ = [
    "MIN_CHECKPOINTS_FOR_CORRELATION",
    "MIN_RUNS_FOR_CORRELATION",
    "POPULATION_COLUMNS",
    "RUN_COLUMNS",
    "SUMMARY_COLUMNS",
    "TooFewCheckpointsWarning",
    "TooFewRunsWarning",
    "consistent_name",
    "pearson",
    "population_summary",
    "read_synergy_table",
    "run_summary",
    "summarize_experiment",
]

#: Columns of the per-run table (reference ``<agent>_process_all_surface.csv``).
RUN_COLUMNS = (
    "Trials",
    "Corr SA_P",
    "Corr SA_PI",
    "Corr SA_E",
    "FSA",
    "DSA",
    "ASA",
    "FP",
    "FPI",
    "FE",
    "FPP",
    "Corr SA_PP",
    "FPPI",
    "Corr SA_PPI",
)
#: Columns of the across-run table (reference ``<agent>_final_summary.csv``; its ``corr_`` typos kept).
POPULATION_COLUMNS = (
    "Algorithms",
    "corr SA_P mean",
    "corr SA_P std",
    "corr SA_PI mean",
    "corr_SA_PI std",
    "corr SA_E mean",
    "corr SA_E std",
    "FP mean",
    "FP std",
    "FPI mean",
    "FPI std",
    "FE mean",
    "FE std",
    "FSA mean",
    "FSA std",
    "DSA mean",
    "DSA std",
    "ASA mean",
    "ASA std",
    "Corr FSA_FP",
    "Corr FSA_FPI",
    "Corr FSA_FE",
    "Corr DSA_FP",
    "Corr DSA_FPI",
    "Corr DSA_FE",
    "Corr ASA_FP",
    "Corr ASA_FPI",
    "Corr ASA_FE",
    "FPP mean",
    "FPP std",
    "corr SA_PP mean",
    "corr SA_PP std",
    "Corr FSA_FPP",
    "Corr DSA_FPP",
    "Corr ASA_FPP",
    "FPPI mean",
    "FPPI std",
    "corr SA_PPI mean",
    "corr_SA_PPI std",
    "Corr FSA_FPPI",
    "Corr DSA_FPPI",
    "Corr ASA_FPPI",
)
_INDICES = ("P", "PI", "E", "PP", "PPI")
#: Fewest runs for a correlation across runs (two points always give r = +-1).
MIN_RUNS_FOR_CORRELATION = 3
#: Fewest checkpoints for a run's correlation over training (Corr SA_P, ...).
MIN_CHECKPOINTS_FOR_CORRELATION = 5


class TooFewCheckpointsWarning(UserWarning):
    """A run's correlations over checkpoints were left NaN: it has fewer than five checkpoints."""


class TooFewRunsWarning(UserWarning):
    """Across-run correlations were left NaN because an agent has fewer than three runs."""


def consistent_name(column: str) -> str:
    """A reference column name with one spelling of the correlations: ``Corr X`` (no ``corr``/``corr_``).

    >>> [consistent_name(c) for c in ("corr SA_P mean", "corr_SA_PI std", "Corr FSA_FP", "FE mean")]
    ['Corr SA_P mean', 'Corr SA_PI std', 'Corr FSA_FP', 'FE mean']
    """
    if column.startswith(("corr ", "corr_")):
        return "Corr " + column[5:]
    return column


#: Columns of ``<experiment>/summary.csv`` (ours, not a reference file): ``Agent`` (the env id), then
#: :data:`POPULATION_COLUMNS` with the correlations spelt one way (:func:`consistent_name`).
#: ``summary.csv`` (ours): ``env_id`` and ``algorithm`` (the names of ``summary_long.csv``, ``checkpoints.csv``
#: and TensorBoard; the reference's final_summary.csv calls them ``Agent`` and ``Algorithms``), then the
#: population columns with one spelling of the correlations.
SUMMARY_COLUMNS = ("env_id", "algorithm", *(consistent_name(c) for c in POPULATION_COLUMNS[1:]))


def pearson(x: Sequence[float], y: Sequence[float]) -> float:
    """Pearson r; NaN for fewer than two points or a constant series.

    Examples
    --------
    >>> pearson([1, 2, 3], [2, 4, 7])
    0.9933992677987828
    >>> pearson([1, 2, 3], [5, 5, 5])
    nan
    """
    a, b = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if a.shape[0] < 2:
        return float("nan")
    da, db = a - a.mean(), b - b.mean()
    denom = np.sqrt((da @ da) * (db @ db))
    return float(da @ db / denom) if denom > 0 else float("nan")


def run_summary(trial: str, table: dict[str, np.ndarray]) -> dict[str, object]:
    """One row of :data:`RUN_COLUMNS` from a run's columns **in training order** (first to final)."""
    sa = table["Surface Area"]
    few = sa.shape[0] < MIN_CHECKPOINTS_FOR_CORRELATION
    if few:
        warnings.warn(f"{trial}: {sa.shape[0]} checkpoint(s), so its correlations over training (Corr SA_P, ...) "
                      f"are NaN: they need at least {MIN_CHECKPOINTS_FOR_CORRELATION} (through two points r is "
                      "always +-1); keep more checkpoints", TooFewCheckpointsWarning, stacklevel=2)
    row: dict[str, object] = {
        "Trials": trial,
        "FSA": float(sa[-1]),
        "DSA": float(sa[-1] - sa[0]),
        "ASA": float(sa.max() - sa.min()),
    }
    for x in _INDICES:
        row[f"F{x}"] = float(table[x][-1])
        row[f"Corr SA_{x}"] = float("nan") if few else pearson(sa, table[x])
    return row


def _mean_std(values: list[float]) -> tuple[float, float]:
    if not values:
        return float("nan"), float("nan")
    arr = np.asarray(values, dtype=np.float64)
    return float(arr.mean()), float(arr.std())


def population_summary(algorithm: str, rows: list[dict[str, object]], env_id: str = "") -> dict[str, object]:
    """One row of :data:`POPULATION_COLUMNS` over the per-run rows of one algorithm (NaN when empty)."""
    out: dict[str, object] = {"Algorithms": algorithm}

    def col(name: str) -> list[float]:
        return [float(r[name]) for r in rows]  # type: ignore[arg-type]

    for x in _INDICES:
        out[f"corr SA_{x} mean"], std = _mean_std(col(f"Corr SA_{x}"))
        out[f"corr_SA_{x} std" if x in ("PI", "PPI") else f"corr SA_{x} std"] = std
        out[f"F{x} mean"], out[f"F{x} std"] = _mean_std(col(f"F{x}"))
    few = 0 < len(rows) < MIN_RUNS_FOR_CORRELATION
    if few:
        who = f"{env_id} {algorithm}" if env_id else algorithm
        warnings.warn(f"{who}: only {len(rows)} run(s), so the across-run correlations (Corr FSA_FP, ...) "
                      f"are written as NaN: they need at least {MIN_RUNS_FOR_CORRELATION} runs (through two "
                      "points r is always +-1); train more seeds", TooFewRunsWarning, stacklevel=2)
    for s in ("FSA", "DSA", "ASA"):
        out[f"{s} mean"], out[f"{s} std"] = _mean_std(col(s))
        for x in _INDICES:
            out[f"Corr {s}_F{x}"] = float("nan") if few else pearson(col(s), col(f"F{x}"))
    return out


def read_synergy_table(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """The numeric columns of a ``synergy.csv`` in training order (first to final checkpoint)."""
    path = Path(path)
    rows = read_csv(path, required=SYNERGY_COLUMNS)
    if not rows:
        raise MotorsynergyError("the table has no rows", where=str(path), fix="run `motorsynergy analyze` again")
    rows = rows[::-1]  # file: final -> first; summaries want training order
    try:
        return {name: np.array([float(r[name]) for r in rows]) for name in SYNERGY_COLUMNS[1:]}
    except ValueError as exc:
        raise MotorsynergyError(f"non-numeric value ({exc})", where=str(path), fix="re-run the analysis") from exc


def _algo_label(algo: str) -> str:
    return algo.upper() if algo.lower() in ("sac", "td3") else algo


def select_runs(found: Sequence[Path], only: Sequence[Path] | None) -> tuple[list[Path], list[Path]]:
    """``(kept, left out)``: the run folders of ``found`` that are in ``only`` (all of them when ``None``).

    Folders are compared by their real path, so a symlinked results root still matches.
    """
    if only is None:
        return list(found), []
    wanted = {Path(p).resolve() for p in only}
    kept = [p for p in found if p.resolve() in wanted]
    return kept, [p for p in found if p.resolve() not in wanted]


def left_out_note(extra: Sequence[Path], root: Path) -> str:
    """The note naming run folders of an experiment that its plan does not hold."""
    names = ", ".join(p.relative_to(root).as_posix() if p.is_relative_to(root) else str(p) for p in extra[:6])
    more = f" and {len(extra) - 6} more" if len(extra) > 6 else ""
    return (f"{len(extra)} run folder(s) under {root} are not in the plan at this scale and are left out: "
            f"{names}{more} (an edited plan? delete them, or put their seeds back in the plan)")


def summarize_experiment(experiment_dir: str | os.PathLike[str], *, no_div: bool = False,
                         runs: Sequence[Path] | None = None) -> Path:
    """Write the per-run and across-run summaries of every analysed run of an experiment.

    Files (``_no_div`` variants with ``no_div=True``), per env id ``<experiment>/summary/<env-id>/``:
    ``process_all_surface.csv`` (:data:`RUN_COLUMNS`, SAC rows first, then TD3, then other algorithms)
    and ``final_summary.csv`` (:data:`POPULATION_COLUMNS`, the reference's names; rows ``SAC``, ``TD3``
    -- NaN when there are no runs, as the reference wrote them -- then others). Across env ids:
    ``<experiment>/summary.csv`` (:data:`SUMMARY_COLUMNS`: one row per env id and algorithm that
    was run) and the tidy ``<experiment>/summary_long.csv`` (env_id, algorithm, trial, level,
    metric, value; the same rows and names). Returns the path of ``summary.csv``.

    ``runs``: summarise only these run folders (a plan's); other folders found are named in a warning.
    """
    root = Path(experiment_dir)
    runs, extra = select_runs(find_runs(root), runs)
    if extra:
        warnings.warn(left_out_note(extra, root), stacklevel=2)
    by_env: dict[str, dict[str, list[dict[str, object]]]] = defaultdict(lambda: defaultdict(list))
    for run in runs:
        table_path = synergy_csv_path(run, no_div=no_div)
        if not table_path.is_file():
            continue
        meta = read_run_json(run)
        trial = str(meta.get("legacy_name") or f"{meta['env_id']}_{meta['algo']}_seed-{meta['seed']}")
        trial += "_no_div" if no_div else ""
        by_env[str(meta["env_id"])][_algo_label(str(meta["algo"]))].append(
            run_summary(trial, read_synergy_table(table_path))
        )
    if not by_env:
        raise MotorsynergyError(
            f"no analysed runs ({synergy_csv_path('', no_div=no_div).name} missing everywhere)",
            where=str(root),
            fix=f"run `motorsynergy analyze {root}{' --no-div' if no_div else ''}` first",
        )
    suffix = "_no_div" if no_div else ""
    summary_rows, long_rows = [], []
    for env_id, groups in sorted(by_env.items()):
        algos = ["SAC", "TD3", *sorted(set(groups) - {"SAC", "TD3"})]
        run_rows = [r for a in algos for r in groups.get(a, [])]
        population = [population_summary(a, groups.get(a, []), env_id) for a in algos]
        folder = root / "summary" / env_id
        write_csv(folder / f"process_all_surface{suffix}.csv", RUN_COLUMNS, run_rows)
        write_csv(folder / f"final_summary{suffix}.csv", POPULATION_COLUMNS, population)
        ran = [row for row in population if groups.get(str(row["Algorithms"]))]  # no all-NaN rows
        summary_rows += [{"env_id": env_id, "algorithm": row["Algorithms"],
                          **{consistent_name(k): v for k, v in row.items() if k != "Algorithms"}} for row in ran]
        for a in algos:
            for r in groups.get(a, []):
                long_rows += [
                    {
                        "env_id": env_id,
                        "algorithm": a,
                        "trial": r["Trials"],
                        "level": "run",
                        "metric": k,
                        "value": r[k],
                    }
                    for k in RUN_COLUMNS[1:]
                ]
        for row in ran:
            long_rows += [
                {
                    "env_id": env_id,
                    "algorithm": row["Algorithms"],
                    "trial": "",
                    "level": "population",
                    "metric": consistent_name(k),
                    "value": row[k],
                }
                for k in POPULATION_COLUMNS[1:]
            ]
    write_csv(
        root / f"summary_long{suffix}.csv", ("env_id", "algorithm", "trial", "level", "metric", "value"), long_rows
    )
    return write_csv(root / f"summary{suffix}.csv", SUMMARY_COLUMNS, summary_rows)
