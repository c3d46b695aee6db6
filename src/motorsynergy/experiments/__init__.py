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

from motorsynergy._lazy import lazy_attributes

#: name -> module: loaded on first use, so that the configs stay cheap to import (command-line help).
_WHERE = {
    "analyze_run_stage": "analyze",
    "summarize_stage": "analyze",
    "CollectReport": "collect",
    "collect_run": "collect",
    "select_checkpoints": "collect",
    "STAGES": "config",
    "PipelineConfig": "config",
    "PipelineReport": "pipeline",
    "run_pipeline": "pipeline",
    "Event": "progress",
    "Progress": "progress",
}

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


__getattr__ = lazy_attributes(__name__, _WHERE)
