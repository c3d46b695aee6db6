r"""The README's main job: a small real experiment, end to end, in a few minutes on 2 cores.

Paper 2's planar 4-joint arm (``VA4dof-Energy0-v0``: reach a target with four joints,
reference analysis settings ``VA4dof``: window [300, 700), 4 spatial and 9
spatiotemporal components) trained with SAC from two seeds, a checkpoint every
other epoch, every checkpoint rolled out 10 × 1000 steps, analysed and summarised.
It is the paper's experiment at a reduced size (20 instead of 30 epochs, 64×64
instead of 256×256 networks, every second checkpoint); chosen by measurement:
the arm learns to reach within these 20 000 steps, so P rises over the checkpoints
while the synergy areas change with it.

The same job as one command::

    motorsynergy run --env VA4dof-Energy0-v0 --seeds 1 2 --epochs 20 --checkpoint-every 2 \
        --hidden 64 64 --batch-size 128 --eval-episodes 0 --experiment demo --results results
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motorsynergy.experiments.config import PipelineConfig
from motorsynergy.experiments.pipeline import PipelineReport, run_pipeline
from motorsynergy.experiments.progress import Progress, format_seconds
from motorsynergy.rollouts.config import CollectConfig

__all__ = ["DemoResult", "demo_config", "development_table", "run_demo"]


def demo_config(
    out: str | os.PathLike[str], *, seeds: tuple[int, ...] = (1, 2), epochs: int = 20
) -> PipelineConfig:
    """The demo experiment; ``out`` is its experiment folder (runs under ``<out>/<env-id>/sac/seed-<k>``)."""
    out = Path(out)
    from motorsynergy.rl.common.config import TrainConfig
    from motorsynergy.rl.sac.config import SACConfig

    return PipelineConfig(
        train=TrainConfig(env_id="VA4dof-Energy0-v0", algo="sac", algo_config=SACConfig(hidden=(64, 64)),
                          seeds=seeds, epochs=epochs, checkpoint_every=2, experiment=out.name,
                          results=str(out.parent), batch_size=128, eval_episodes=0),
        collect=CollectConfig(n_episodes=10, n_steps=1000),
    )


@dataclass
class DemoResult:
    """What the demo made: the pipeline report and the development table it prints."""

    report: PipelineReport
    table: list[dict[str, float]]
    """One row per checkpoint (training order): epoch, then the mean over seeds of P, E, SA, spatial area."""
    summary: Path | None


def development_table(config: PipelineConfig) -> list[dict[str, float]]:
    """Mean over seeds, per checkpoint, of P, E, Surface Area and Spatial area from each run's synergy.csv."""
    per_epoch: dict[int, list[dict[str, float]]] = {}
    for run in config.run_dirs():
        with open(run / "synergy.csv", newline="") as handle:
            for row in csv.DictReader(handle):
                per_epoch.setdefault(int(row["Checkpoint"].lstrip("C")), []).append(
                    {k: float(row[k]) for k in ("P", "E", "Surface Area", "Spatial area")}
                )
    return [
        {"epoch": float(epoch), **{k: float(np.mean([r[k] for r in rows])) for k in rows[0]}}
        for epoch, rows in sorted(per_epoch.items())
    ]


def _print_table(table: list[dict[str, float]], progress: Progress) -> None:
    lines = [f"{'checkpoint':>10}  {'P':>9}  {'E':>8}  {'SA':>6}  {'spatial':>7}"]
    lines += [
        f"{int(r['epoch']):>10}  {r['P']:>9.1f}  {r['E']:>8.2f}  {r['Surface Area']:>6.3f}"
        f"  {r['Spatial area']:>7.3f}"
        for r in table
    ]
    for line in lines:
        progress.emit_line("demo", "mean over seeds", line)


def run_demo(
    out: str | os.PathLike[str],
    *,
    seeds: tuple[int, ...] = (1, 2),
    epochs: int = 20,
    progress: Progress | None = None,
    collect_processes: int = 1,
    collect_during_training: int = 0,
) -> DemoResult:
    """Run (or finish, or just re-print) the demo in experiment folder ``out``; print how synergy developed.

    ``collect_processes``, ``collect_during_training``: see
    :func:`~motorsynergy.experiments.pipeline.run_pipeline` (``motorsynergy demo`` collects its seeds side
    by side, one process per free core, and while they train where the training leaves a core free).
    """
    progress = progress or Progress()
    config = demo_config(out, seeds=seeds, epochs=epochs)
    report = run_pipeline(config, progress=progress, collect_processes=collect_processes,
                          collect_during_training=collect_during_training)
    table = development_table(config)
    _print_table(table, progress)
    if len(table) >= 2:
        first, last = table[0], table[-1]
        progress.emit_line(
            "demo",
            "development",
            f"P {first['P']:.1f} -> {last['P']:.1f}, E {first['E']:.2f} -> {last['E']:.2f}, "
            f"SA {first['Surface Area']:.3f} -> {last['Surface Area']:.3f}, spatial area "
            f"{first['Spatial area']:.3f} -> {last['Spatial area']:.3f} (epoch {int(first['epoch'])} -> "
            f"{int(last['epoch'])}) in {format_seconds(report.seconds)}",
        )
    summary = report.summary if isinstance(report.summary, Path) else None
    if summary is not None and summary.is_file():
        with open(summary, newline="") as handle:
            for row in csv.DictReader(handle):
                if row.get("algorithm") == "SAC":
                    progress.emit_line(
                        "demo",
                        "across seeds",
                        "corr(SA, P) {Corr SA_P mean}, corr(SA, E) {Corr SA_E mean}, FSA {FSA mean}, "
                        "DSA {DSA mean}, ASA {ASA mean}".format(
                            **{k: f"{float(v):.3f}" for k, v in row.items() if k not in ("env_id", "algorithm")}
                        ),
                    )
    progress.emit_line("demo", "files", f"runs under {config.experiment_dir}, summary {summary}")
    if report.report_html is not None:
        progress.emit_line("demo", "report", f"open {report.report_html}")
    return DemoResult(report=report, table=table, summary=summary)
