"""``motorsynergy reproduce PLAN --scale S --jobs N``: a plan's runs side by side, then its figures and claims.

The plan (:mod:`motorsynergy.experiments.plan`) is cut into jobs, one per (run, seed); each job is a
single-seed pipeline (train → collect → analyze) in its own single-threaded process, N at a time.
Then the experiment ``<results>/<plan>-<scale>`` is summarised, its report written, the plan's group
figures drawn (``groups/``) and its claims tested (``claims.md``, :mod:`motorsynergy.experiments.claims`).

Why it is safe to stop and run again: the whole call holds the experiment's lock (a second
``reproduce`` of the same plan and scale fails at once); no two jobs share a run folder (the plan's
jobs are one per folder); every job resumes its run from the last complete checkpoint and skips
what is done and current (the pipeline's rules, docs/pipeline.md), so a killed ``reproduce`` redoes
nothing that was finished, and a job that crashed does not stop the others. At the end every
failure is listed with the command that retries it.

Executors: ``local`` (subprocesses on this machine) and ``ray`` (:mod:`motorsynergy.experiments.executors.ray`,
an existing Ray cluster; a lost worker's job is retried elsewhere and resumes from its checkpoint).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.cost import record_observed, speed_key, with_reused_workers
from motorsynergy.experiments.executors.local import reuses_workers, run_local, stop_workers
from motorsynergy.experiments.jobs import (
    JOB_STAGES,
    JobResult,
    find_job,
    job_files,
    job_fingerprint,
    read_status,
    retry_command,
    run_job,
    select_jobs,
)
from motorsynergy.experiments.overview import Overview
from motorsynergy.experiments.plan import Job, Plan, run_slug
from motorsynergy.experiments.plan_file import load_plan
from motorsynergy.experiments.progress import Progress
from motorsynergy.experiments.schedule import cached_costs, longest_first, record_finish

__all__ = ["JOB_STAGES", "JobResult", "Overview", "ReproduceResult", "find_job", "finish_plan", "job_files",
           "job_fingerprint", "read_status", "reproduce", "run_job", "run_local", "select_jobs", "stop_workers"]

@dataclass
class ReproduceResult:
    """What a :func:`reproduce` call did."""

    experiment: Path
    results: list[JobResult] = field(default_factory=list)
    report: Path | None = None
    claims: Path | None = None
    figures: list[Path] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def failures(self) -> list[JobResult]:
        return [r for r in self.results if not r.ok]


# --------------------------------------------------------------------------------------------- finish
def finish_plan(plan: Plan, scale: str, results: str | Path, progress: Progress | None = None) -> dict[str, Any]:
    """Summarise the experiment, write its report, draw the plan's group figures and test its claims."""
    from motorsynergy.experiments.analyze import summarize_stage
    from motorsynergy.experiments.claims_report import write_claims
    from motorsynergy.experiments.report import report_stage

    progress = progress or Progress()
    at = plan.at(scale, results)
    runs = at.run_dirs  # the tables hold exactly the plan's runs
    summary, _ = summarize_stage(at.experiment, progress=progress, runs=runs)
    report, _ = report_stage(at.experiment, progress=progress, runs=runs)
    figures = draw_group_figures(plan, scale, results)
    claims = write_claims(plan, scale, results)
    progress.emit_line("reproduce", plan.experiment(scale), f"report {report}; claims {claims}")
    return {"summary": summary, "report": report, "figures": figures, "claims": claims}


def group_runs(plan: Plan, scale: str, results: str | Path, names: Sequence[str]) -> list[Any]:
    """The plots' groups of the plan runs ``names`` (one group per run, labelled with its name)."""
    from motorsynergy.plots.data import Group, Run

    jobs = plan.jobs(scale, results)
    groups = []
    for name in names:
        dirs = [j.run_dir for j in jobs if j.run == name and (j.run_dir / "synergy.csv").is_file()]
        if not dirs:  # the run may be shared with another name (same folder): look it up by config
            run = plan.get_run(name)
            dirs = [d for d in plan.pipeline_config(run, scale, results, plan.seeds(run, scale)).run_dirs()
                    if (d / "synergy.csv").is_file()]
        if dirs:
            groups.append(Group(name, tuple(Run.load(d) for d in dirs)))
    return groups


def draw_group_figures(plan: Plan, scale: str, results: str | Path) -> list[Path]:
    """``groups/<group>/<kind>.png`` for every group and figure kind the plan names."""
    from motorsynergy.plots import save_figure
    from motorsynergy.plots.kinds import draw

    experiment = Path(results) / plan.experiment(scale)
    written = []
    for group in plan.groups_at(scale):
        groups = group_runs(plan, scale, results, group.runs)
        if not groups:
            continue
        for kind in group.figures:
            fig = draw(kind, groups)
            path = experiment / "groups" / run_slug(group.name) / f"{kind}.png"
            path.parent.mkdir(parents=True, exist_ok=True)
            save_figure(fig, path)
            import matplotlib.pyplot as plt

            plt.close(fig)
            written.append(path)
    return written


def check_plan_jobs(jobs: Sequence[Job]) -> None:
    """:func:`~motorsynergy.experiments.pipeline.check_before_training` for each job, naming the job."""
    from motorsynergy.experiments.pipeline import check_before_training

    checked: set[str] = set()
    for job in jobs:
        key = repr((job.run, job.config.collect, sorted(dict(job.config.analysis).items())))
        if key in checked:
            continue  # the seeds of a run share their settings
        checked.add(key)
        try:
            check_before_training(dataclasses.replace(job.config, stages=JOB_STAGES))
        except MotorsynergyError as exc:
            raise MotorsynergyError(f"run {job.run!r} at scale {job.scale!r}: {exc.what}", where=exc.where,
                                    fix=exc.fix) from exc


def _vmapped_seeds(plan: Plan, scale: str, asked: bool | None, progress: Progress) -> bool:
    """Whether the seeds of each run train in one process: forced by ``asked``, else the scale's
    ``vmap_seeds`` when a GPU is here; a scale that asks for it on a machine without one falls back
    to one single-threaded CPU process per seed, and says so."""
    if asked is not None:
        return asked
    if not plan.wants_vmapped_seeds(scale):
        return False
    from motorsynergy.experiments.jobs import accelerator_backend

    backend = accelerator_backend()
    if backend != "cpu":
        progress.emit_line("reproduce", plan.experiment(scale),
                           f"JAX backend {backend}: the seeds of each run train in one vmapped process")
        return True
    progress.emit_line("reproduce", plan.experiment(scale),
                       f"scale {scale!r} is meant for a GPU (the seeds of each run vmapped in one process), but "
                       "JAX finds none here (backend cpu): running the CPU path instead, one single-threaded "
                       "process per seed, --jobs at a time (install the CUDA build with pip install -e "
                       "'.[cuda]' on a GPU machine; --vmap-seeds forces one process per run)")
    return False


def _record_observed(results: Sequence[JobResult], workers: int, progress: Progress, label: str) -> None:
    """Cache what the finished jobs took against plan's estimate, so that the next ``plan`` scales by it."""
    done = [(r.job, r.seconds) for r in results if r.ok and not r.skipped]
    try:
        ratios = record_observed(done, workers, reused={r.job.label for r in results if r.reused})
    except OSError:  # an unwritable cache costs the next estimate its calibration, never the results
        return
    if ratios:
        runs: dict[str, list[str]] = {}
        for job, _ in done:
            names = runs.setdefault(speed_key(job), [])
            if job.run not in names:
                names.append(job.run)
        text = ", ".join(f"{'/'.join(runs[key])} {r:.2f}" for key, r in ratios.items())
        progress.emit_line("reproduce", label, f"the jobs took {text} x plan's estimate ({workers} side by side); "
                           f"plan --jobs {workers} scales its estimate by it from now on")


# --------------------------------------------------------------------------------------------- entry
def reproduce(
    source: str | Path,
    scale: str,
    *,
    results: str | Path = "results",
    jobs: int = 1,
    executor: str = "local",
    address: str | None = None,
    only: Sequence[str] = (),
    stream: TextIO | None = sys.stdout,
    tty: bool | None = None,
    runner: Callable[..., list[JobResult]] | None = None,
    vmap_seeds: bool | None = None,
    learner_state: str | None = None,
) -> ReproduceResult:
    """Run every job of ``source`` at ``scale`` (``jobs`` at a time), then finish the plan.

    Holds the experiment's lock for the whole call. Returns every job's result; the plan is
    finished (summary, report, figures, claims) only when every selected job succeeded.
    ``vmap_seeds``: train the seeds of each run in one process (``None``: as the scale says, on a GPU).
    ``learner_state``: the learner state's layout for every job, ``"leaves"`` or ``"flat"`` (``None``: as the
    plan says; docs/training.md, "Speed notes": flat is faster at small networks, and not the same bits).
    """
    from motorsynergy.fileio import folder_lock

    started = time.perf_counter()
    plan = load_plan(source)
    vmapped = _vmapped_seeds(plan, scale, vmap_seeds, Progress(stream))
    all_jobs = plan.jobs(scale, results, vmap_seeds=vmapped, learner_state=learner_state)
    selected = select_jobs(all_jobs, only)
    check_plan_jobs(selected)  # every stage's settings, before the first job trains
    experiment = Path(results) / plan.experiment(scale)
    if int(jobs) < 1:
        raise MotorsynergyError(f"--jobs must be >= 1, got {jobs}", where="--jobs", fix="e.g. --jobs 2")
    out = ReproduceResult(experiment)
    with folder_lock(experiment, what=f"experiment {experiment}"):
        costs = cached_costs(selected, int(jobs))  # plan's estimate, from the cached speeds
        estimates = {label: float(c.seconds or 0.0) for label, c in costs.items()}
        # the local workers run job after job: only the first job of each pays a fresh process's start
        expected = (with_reused_workers(list(costs.values()), int(jobs))
                    if executor == "local" and runner is None and reuses_workers() else estimates)
        overview = Overview(f"{plan.name} at scale {scale!r}", selected, int(jobs), stream, tty=tty,
                            estimates=expected,
                            after_training={label: float(c.collect_seconds or 0.0) for label, c in costs.items()})
        if runner is None:
            if executor == "local":
                runner = run_local
            elif executor == "ray":
                from motorsynergy.experiments.executors.ray import run_ray

                def runner(*args: Any, **kwargs: Any) -> list[JobResult]:
                    return run_ray(*args, address=address, **kwargs)
            else:
                raise MotorsynergyError(f"unknown executor {executor!r}", where="--executor",
                                        fix="use local or ray")
        out.results = runner(plan, longest_first(selected, estimates), results, experiment, int(jobs), overview)
        overview.close()
        progress = Progress(stream)
        _record_observed(out.results, int(jobs), progress, plan.experiment(scale))
        for failure in out.failures:
            progress.emit_line("reproduce", "failed", f"{failure.job.label}: {failure.error or 'see the log'}"
                               f" (log {failure.log}); retry: "
                               f"{retry_command(str(source), failure.job, results, executor, address)}")
        if not out.failures and len(selected) == len(all_jobs):
            finishing = time.perf_counter()
            finished = finish_plan(plan, scale, results, progress)
            record_finish(plan.experiment(scale), time.perf_counter() - finishing)
            out.report, out.claims, out.figures = finished["report"], finished["claims"], finished["figures"]
        elif not out.failures:
            progress.emit_line("reproduce", plan.experiment(scale),
                               "the selected jobs are done; run without --only to finish the plan")
    out.seconds = time.perf_counter() - started
    return out
