"""The order and timing of a plan's jobs from the cached costs alone: nothing is measured here.

``reproduce``'s coordinator must not start JAX's backend (on a GPU it would hold most of the device's
memory for the whole plan), so it orders its queue and times the plan's finish from the speed cache of
:mod:`motorsynergy.experiments.cost`, never by measuring: the estimates by learner shape
(:func:`cached_estimates`), the longest jobs first (:func:`longest_first`), and the seconds the last
finish of an experiment took here (:func:`record_finish`, :func:`last_finish`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence

from motorsynergy.experiments.cost import JobCost, cpu_model, job_cost, learner_shape, read_cache, write_cache
from motorsynergy.experiments.plan import Job

__all__ = ["cached_costs", "cached_estimates", "last_finish", "longest_first", "record_finish"]


def cached_costs(jobs: Sequence[Job], workers: int | None = None) -> dict[str, JobCost]:
    """Each job's cost (:func:`job_cost`) from the cached speeds alone, by label.

    Nothing is measured, and JAX's backend is not started (the coordinator of ``reproduce`` must not
    take GPU memory), so a shape's speed is the cached one of this CPU model and JAX version where
    there is one, else any cached one. Jobs whose shape has no cached speed are left out.
    """
    speeds = _cached_speeds_by_shape()
    costs = (job_cost(job, speeds.get(json.dumps(learner_shape(job))), workers) for job in jobs)
    return {c.job.label: c for c in costs if c.seconds is not None}


def cached_estimates(jobs: Sequence[Job], workers: int | None = None) -> dict[str, float]:
    """Each job's estimated seconds on one core from the cached speeds alone, by label (:func:`cached_costs`)."""
    return {label: float(c.seconds) for label, c in cached_costs(jobs, workers).items() if c.seconds is not None}


def _finish_key(experiment: str) -> str:
    return json.dumps(["finish", cpu_model(), experiment])


def record_finish(experiment: str, seconds: float) -> None:
    """Cache how long the last finish (summary, report, figures, claims) of ``experiment`` took here."""
    try:
        cache = read_cache()
        cache[_finish_key(experiment)] = {"seconds": float(seconds), "recorded": time.time()}
        write_cache(cache)
    except OSError:  # an unwritable cache costs the next plan this line, never the results
        pass


def last_finish(experiment: str) -> float | None:
    """Seconds the last finish of ``experiment`` took on this CPU model, if ``reproduce`` recorded one."""
    entry = read_cache().get(_finish_key(experiment))
    return float(entry["seconds"]) if isinstance(entry, dict) and "seconds" in entry else None


def longest_first(jobs: Sequence[Job], estimates: dict[str, float] | None = None) -> list[Job]:
    """``jobs`` in the order a pool of workers finishes soonest: the longest estimated first.

    Greedy longest-processing-time scheduling: with the long jobs started first, the short ones
    fill the gaps at the end, and no worker idles while one long job is left alone (on Paper 1's
    quick plan, the FullCheetah jobs, about twice as long as the others, came last in plan order).
    ``estimates`` default to :func:`cached_estimates`; a job without one is ranked by its env steps
    at the slowest estimated rate (all by env steps when there is none). Equal estimates keep the
    plan's order.
    """
    estimates = cached_estimates(jobs) if estimates is None else estimates
    known = [estimates[j.label] / max(j.env_steps, 1) for j in jobs if j.label in estimates]
    per_step = max(known) if known else 1.0
    return sorted(jobs, key=lambda j: -estimates.get(j.label, j.env_steps * per_step))


def _cached_speeds_by_shape() -> dict[str, dict[str, float]]:
    """Cached speeds keyed by learner shape alone; this CPU model's and JAX version's win."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        here = f":{cpu_model()}:jax-{version('jax')}"
    except PackageNotFoundError:
        here = "\0"
    entries = []
    for key, speed in read_cache().items():
        try:
            machine, *shape = json.loads(key)
        except (ValueError, TypeError):
            continue
        if isinstance(speed, dict) and "train" in speed:
            entries.append((str(machine).endswith(here), json.dumps(shape), speed))
    # other machines' first, then this one's over them
    return {shape: speed for _, shape, speed in sorted(entries, key=lambda e: e[0])}
