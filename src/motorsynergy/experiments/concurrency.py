"""How many jobs side by side are fastest on this machine: measured, cached, chosen by ``--jobs auto``.

One single-threaded training process is not always one core's worth of work: JAX dispatches the learning
call asynchronously, so an unpinned process overlaps the env step with the update and can keep about 1.5
cores busy. On a 2-core machine two jobs then contend, and whether 2 jobs finish a plan sooner than 1
depends on the machine. So it is measured: for ``n = 1 .. cores`` processes, ``n`` copies of a short
training run of the plan's first learner shape start together, and the aggregate env-steps per second of
wall time is recorded; the fastest ``n`` is the machine's choice. The measurements are cached with the
speeds of :mod:`motorsynergy.experiments.cost` (same file, keyed by machine and learner shape), so a plan
pays for them once (three interleaved rounds; about a minute per ``n`` on a small machine).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from typing import Any

from motorsynergy.experiments.plan import Job, Plan

__all__ = ["JOBS_MODEL", "best_jobs", "choose_jobs", "describe", "jobs_argument", "measure_concurrency",
           "usable_cores"]

#: Version of the concurrency measurement; a cached entry of another version is measured again.
JOBS_MODEL = 2

#: The child process: trains STEPS env steps of a job's learner shape and prints its wall seconds.
_CHILD = """\
import json, sys, time, dataclasses
from motorsynergy.rollouts.dispatch import prefer_single_threaded_xla, use_compilation_cache
prefer_single_threaded_xla(); use_compilation_cache()
from motorsynergy.experiments.plan_file import load_plan
from motorsynergy.experiments.jobs import find_job
from motorsynergy.rl import Trainer
plan_path, scale, run, seed, steps, results = sys.argv[1:7]
job = find_job(load_plan(plan_path).jobs(scale, results), run, int(seed))
train = dataclasses.replace(job.config.train, seeds=(int(seed),), epochs=1, eval_episodes=0,
                            results=results, experiment="jobs", warmup_steps=300, resume=False)
trainer = Trainer(train)
trainer.collector.warmup(300)
trainer.collector.learn(50, trainer.seed_batch)  # the compile
print("ready", flush=True)
sys.stdin.readline()  # every process starts timing together
started = time.perf_counter()
trainer.collector.learn(int(steps), trainer.seed_batch)
print(json.dumps({"seconds": time.perf_counter() - started}), flush=True)
"""


def usable_cores() -> int:
    """The cores this process may run on (its affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _run_together(plan: Plan, job: Job, n: int, steps: int) -> float:
    """Aggregate env-steps/s of wall time of ``n`` processes training ``steps`` each, started together."""
    from motorsynergy.experiments.jobs import worker_env

    with tempfile.TemporaryDirectory() as results:  # each child's run folder goes here, removed after
        children = [subprocess.Popen([sys.executable, "-c", _CHILD, str(plan.path), job.scale, job.run,
                                      str(job.seed), str(steps), f"{results}/{i}"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=worker_env())
                    for i in range(n)]
        try:
            for child in children:
                line = child.stdout.readline() if child.stdout else ""
                if line.strip() != "ready":
                    raise RuntimeError(f"a measuring process failed to start: {line!r}")
            for child in children:
                child.stdin.write("go\n")  # type: ignore[union-attr]
                child.stdin.flush()  # type: ignore[union-attr]
            seconds = [json.loads(child.stdout.readline())["seconds"] for child in children]  # type: ignore
        finally:
            for child in children:
                child.kill()
                child.wait()
    return n * steps / max(max(seconds), 1e-9)


Runner = Callable[[Plan, Job, int, int], float]


def measure_concurrency(plan: Plan, job: Job, cores: int | None = None, steps: int = 600,
                        runner: Runner | None = None, rounds: int = 3) -> dict[str, Any]:
    """``{"rates": {n: aggregate env-steps/s}, "best": n}`` for ``n = 1 .. cores`` processes side by side.

    The counts are measured in ``rounds`` interleaved rounds (1, 2, .., 1, 2, ..) and each keeps its best
    round: on a shared VM the machine's speed drifts by tens of percent within a minute (measured:
    one process 431-824 env-steps/s on the same 2 cores), and a single pass would credit that drift to
    the count measured second.
    """
    cores = cores or usable_cores()
    run = runner or _run_together
    rates = {n: 0.0 for n in range(1, cores + 1)}
    for _ in range(max(1, int(rounds))):
        for n in rates:
            rates[n] = max(rates[n], float(run(plan, job, n, steps)))
    return {"rates": {str(n): r for n, r in rates.items()}, "best": best_jobs(rates), "model": JOBS_MODEL,
            "cores": cores, "measured": time.time()}


def choose_jobs(plan: Plan, scale: str, results: str = "results", *, measure: bool = True,
                on_measure: Callable[[Job], None] | None = None,
                runner: Runner | None = None) -> tuple[int, dict[str, Any] | None]:
    """``(jobs, measurement)`` for ``--jobs auto``: the cached or newly measured choice for the plan's
    first learner shape (the one most jobs share), or ``(usable cores, None)`` without a measurement."""
    from motorsynergy.experiments.cost import read_cache, speed_key, write_cache

    jobs = plan.jobs(scale, results)
    job = jobs[0]
    key = "jobs:" + speed_key(job)
    cache = read_cache()
    entry = cache.get(key)
    cores = usable_cores()
    if entry is None or entry.get("model") != JOBS_MODEL or entry.get("cores") != cores:
        if not measure:
            return cores, None
        if on_measure is not None:
            on_measure(job)
        entry = measure_concurrency(plan, job, cores, runner=runner)
        cache[key] = entry
        write_cache(cache)
    return int(entry["best"]), entry


def best_jobs(rates: Mapping[int, float], tolerance: float = 0.05) -> int:
    """The fewest jobs within ``tolerance`` of the fastest aggregate rate (fewer processes, less memory)."""
    top = max(rates.values())
    return min(n for n, r in rates.items() if r >= (1.0 - tolerance) * top)


def jobs_argument(text: str) -> int | str:
    """``--jobs``: a whole number >= 1, or ``auto`` (measured here, :func:`choose_jobs`)."""
    import argparse

    if text == "auto":
        return "auto"
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number or 'auto', got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def describe(jobs: int, entry: Mapping[str, Any] | None) -> str:
    """One line: the chosen number and the measured aggregate speeds it rests on."""
    if entry is None:
        return f"--jobs auto: {jobs} (one per usable core; not measured, run without --no-measure)"
    rates = ", ".join(f"{n} side by side: {float(r):.0f} env-steps/s" for n, r in sorted(entry["rates"].items()))
    return f"--jobs auto: {jobs}, the fastest measured here ({rates}; wall time, all processes together)"
