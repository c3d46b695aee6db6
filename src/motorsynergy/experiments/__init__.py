"""Experiments: the pipeline that turns a training command into synergy summaries.

    train → collect → analyze → summarize

:func:`run_pipeline` runs the stages of a :class:`PipelineConfig`; each stage skips
outputs that are complete and current (recorded in ``pipeline.json`` manifests, see
:mod:`motorsynergy.experiments.manifest`) and redoes missing, corrupt or stale ones,
so an interrupted pipeline is finished by running it again. :func:`collect_run` is
the collect stage alone (``motorsynergy collect``); :mod:`motorsynergy.experiments.demo`
is the README's main job.
"""

from __future__ import annotations

from motorsynergy.experiments.analyze import analyze_run_stage, summarize_stage
from motorsynergy.experiments.collect import CollectReport, collect_run, select_checkpoints
from motorsynergy.experiments.pipeline import STAGES, PipelineConfig, PipelineReport, run_pipeline
from motorsynergy.experiments.progress import Event, Progress

__all__ = [
    "STAGES",
    "CollectReport",
    "Event",
    "PipelineConfig",
    "PipelineReport",
    "Progress",
    "analyze_run_stage",
    "collect_run",
    "run_pipeline",
    "select_checkpoints",
    "summarize_stage",
]
