"""The jobs of a plan: one (run, seed) each, its process, its files, its identity, and how it ended.

Shared by every executor (:mod:`motorsynergy.experiments.executors.local`,
:mod:`motorsynergy.experiments.executors.ray`) and by :mod:`motorsynergy.experiments.reproduce`, which
imports them, never the other way round. A job is run by ``python -m motorsynergy.experiments.worker``
(:func:`worker_argv`, :func:`worker_env`), writes its log and status file (:func:`job_files`), and a job
that ended well with the same config is not started again (:func:`finished_earlier`).
"""

from __future__ import annotations

import dataclasses
import json
import os
import shlex
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.plan import Job, Plan, run_slug
from motorsynergy.experiments.progress import Progress
from motorsynergy.threads import SINGLE_THREAD_BLAS_ENV

__all__ = [
    "JOB_STAGES",
    "JobResult",
    "accelerator_backend",
    "find_job",
    "finished_earlier",
    "jax_in_child",
    "job_files",
    "job_fingerprint",
    "jobs_dir",
    "last_error",
    "prepare_job",
    "read_status",
    "retry_command",
    "run_job",
    "select_jobs",
    "with_parent_death_signal",
    "worker_args",
    "worker_argv",
    "worker_command",
    "worker_env",
]

#: The stages of one job; summarize and report run once for the whole plan, after every job.
JOB_STAGES = ("train", "collect", "analyze")


def run_job(job: Job, progress: Progress | None = None) -> Any:
    """Train, collect and analyse one (run, seed); the caller holds the experiment's lock.

    A job that trained several seeds (``--vmap-seeds``) collects its runs side by side on its share of the
    cores (``$MOTORSYNERGY_COLLECT_PROCESSES``, set by :func:`worker_env`), and a job whose share leaves
    cores beside its training collects its checkpoints while it trains
    (:func:`~motorsynergy.experiments.follow_collect.follow_processes`); a worker process is a ``__main__``
    program, so it may start the child processes that takes.
    """
    from motorsynergy.experiments.follow_collect import follow_processes
    from motorsynergy.experiments.parallel_collect import collect_processes
    from motorsynergy.experiments.pipeline import run_pipeline

    config = dataclasses.replace(job.config, stages=JOB_STAGES)
    return run_pipeline(config, progress=progress, lock=False,
                        collect_processes=collect_processes(len(job.run_dirs)),
                        collect_during_training=follow_processes(len(job.run_dirs)))


def job_fingerprint(job: Job) -> str:
    """A hash of everything a job's result depends on: its whole pipeline config (and the package version)."""
    import hashlib

    from motorsynergy import __version__
    from motorsynergy.rl.common.config import config_to_dict

    text = json.dumps([__version__, config_to_dict(job.config)], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def finished_earlier(job: Job, status: Path) -> bool:
    """Whether ``job`` ended well in an earlier call with the same config and its outputs are still there.

    Saves starting a process (and JAX) per finished job when a plan is resumed; anything less
    certain (another config, a missing table, a run not complete) runs the job, whose pipeline then
    skips or redoes each stage by its own rules.
    """
    from motorsynergy.rundata import read_run_json

    record = read_status(status)
    if record.get("state") != "done" or record.get("fingerprint") != job_fingerprint(job):
        return False
    for run in job.run_dirs:
        if not all((run / name).is_file() for name in ("synergy.csv", "checkpoints.csv", "run.json")):
            return False  # checkpoints.csv: written by this version's analysis (an older one is analysed again)
        try:
            if read_run_json(run).get("status") != "complete":
                return False
        except MotorsynergyError:
            return False
    return True


def prepare_job(job: Job, experiment: Path, overview: Any, out: list[JobResult], *,
                tag: str = "") -> tuple[Path, Path] | None:
    """The job's log and status files, ready for a new attempt; ``None`` when it finished earlier.

    For every executor. A job that :func:`finished_earlier` is reported as done without starting it
    (a skipped :class:`JobResult` in ``out`` and on the overview). Otherwise its folder exists, the status
    file of an earlier attempt is gone (the worker writes a new one when it starts, which is how the
    executor tells that it started), and the log, appended to so that every attempt's output stays, has a
    header line with the time, the job and ``tag`` (the executor, when it is not the local one).
    """
    log, status = job_files(experiment, job)
    if finished_earlier(job, status):
        overview.job_started(job, quiet=True)
        result = JobResult(job, 0, 0.0, log, skipped=True)
        out.append(result)
        overview.job_finished(result)
        return None
    log.parent.mkdir(parents=True, exist_ok=True)
    status.unlink(missing_ok=True)
    with open(log, "ab") as handle:
        handle.write(f"\n=== {time.strftime('%Y-%m-%d %H:%M:%S')} {job.label}{tag}\n".encode())
    return log, status


def find_job(jobs: Sequence[Job], run: str, seed: int) -> Job:
    """The job of ``run`` that trains ``seed`` (a vmapped job trains several)."""
    for job in jobs:
        if job.run == run and int(seed) in job.all_seeds:
            return job
    raise MotorsynergyError(f"the plan has no job {run!r} seed {seed}", where="--only",
                            fix="motorsynergy plan PLAN --scale S lists the runs and seeds")


def select_jobs(jobs: Sequence[Job], only: Sequence[str] = ()) -> list[Job]:
    """The jobs named by ``only`` (``RUN`` or ``RUN:SEED``; all when empty)."""
    if not only:
        return list(jobs)
    chosen: list[Job] = []
    names = sorted({j.run for j in jobs})
    for item in only:
        run, _, seed = item.rpartition(":") if ":" in item else (item, "", "")
        matches = [j for j in jobs if j.run == run and (not seed or seed in map(str, j.all_seeds))]
        if not matches:
            raise MotorsynergyError(f"no job matches {item!r}", where="--only",
                                    fix=f"use RUN or RUN:SEED with RUN one of {names}")
        chosen += [j for j in matches if j not in chosen]
    return chosen


@dataclass
class JobResult:
    """How one job ended."""

    job: Job
    returncode: int
    seconds: float
    log: Path
    error: str = ""
    skipped: bool = False
    """Finished in an earlier call with the same config (no process started)."""
    reused: bool = False
    """Ran in a worker process that had run a job before (the local executor's workers run job after job)."""

    @property
    def ok(self) -> bool:
        return self.returncode == 0


def jobs_dir(experiment: Path) -> Path:
    """Where the jobs' logs and status files go: ``<experiment>/jobs``."""
    return experiment / "jobs"


def job_files(experiment: Path, job: Job) -> tuple[Path, Path]:
    """The log and the status file of ``job``."""
    stem = (f"{run_slug(job.run)}-seeds-{'-'.join(map(str, job.all_seeds))}" if job.vmapped
            else f"{run_slug(job.run)}-seed-{job.seed}")
    return jobs_dir(experiment) / f"{stem}.log", jobs_dir(experiment) / f"{stem}.json"


def worker_command() -> list[str]:
    """The command of a worker process, without its arguments (:mod:`motorsynergy.experiments.worker`)."""
    return [sys.executable, "-m", "motorsynergy.experiments.worker"]


def worker_args(plan: Plan, job: Job, results: str | Path, status: Path) -> list[str]:
    """The worker's arguments for ``job``: on its command line, or in a request to a serving worker."""
    return ["--plan", str(plan.path), "--scale", job.scale, "--run", job.run, "--seed", str(job.seed),
            "--results", str(results), "--status", str(status), *(["--vmap-seeds"] if job.vmapped else []),
            "--learner-state", str(job.config.train.learner_state)]  # the plan's, or reproduce's override


def worker_argv(plan: Plan, job: Job, results: str | Path, status: Path) -> list[str]:
    """The command line of the process that runs ``job`` (alone)."""
    return worker_command() + worker_args(plan, job, results, status)


def retry_command(source: str, job: Job, results: str | Path, executor: str = "local",
                  address: str | None = None) -> str:
    """The command that runs ``job`` again (alone, on the same executor), for the failure list."""
    argv = ["motorsynergy", "reproduce", source, "--scale", job.scale, "--results", str(results),
            "--only", job.run if job.vmapped else f"{job.run}:{job.seed}"]
    if job.vmapped:
        argv.append("--vmap-seeds")
    if job.config.train.learner_state != "leaves":
        argv += ["--learner-state", str(job.config.train.learner_state)]
    if executor != "local":
        argv += ["--executor", executor] + (["--address", address] if address else [])
    return shlex.join(argv)


#: Runs ``argv[3:]`` (``exec``) after asking the kernel to send it signal ``argv[2]`` when its parent
#: dies (Linux ``PR_SET_PDEATHSIG``); exits 137 at once if the parent (pid ``argv[1]``) is already gone.
#: Without ``prctl`` (not Linux) it just execs. A launcher rather than a ``preexec_fn``: forking a
#: process that has started JAX's threads and running Python in the child can deadlock.
LAUNCHER = """\
import ctypes, os, signal, sys
try:
    ctypes.CDLL(None, use_errno=True).prctl(1, int(sys.argv[2]))  # PR_SET_PDEATHSIG
except (OSError, AttributeError):
    pass
if os.getppid() != int(sys.argv[1]):
    sys.exit(137)
os.execv(sys.argv[3], sys.argv[3:])
"""


def with_parent_death_signal(argv: Sequence[str], signum: int) -> list[str]:
    """``argv`` run through :data:`LAUNCHER`: the kernel sends it ``signum`` when this process dies."""
    return [sys.executable, "-c", LAUNCHER, str(os.getpid()), str(int(signum)), *argv]


def worker_env(gpu_processes: int = 0, side_by_side: int = 1) -> dict[str, str]:
    """The environment of a job process: single-threaded XLA and BLAS on the CPU; with ``gpu_processes``
    sharing one GPU, each may take ``0.9 / gpu_processes`` of its memory (JAX would take 75 % each;
    only GPU and TPU clients read the variable, so it is set whatever the backend). With ``side_by_side``
    jobs on this machine, each collects on at most its share of the cores (``$MOTORSYNERGY_COLLECT_PROCESSES``)."""
    from motorsynergy.experiments.parallel_collect import PROCESSES_ENV, usable_cores
    from motorsynergy.rollouts.dispatch import XLA_SINGLE_THREAD

    env = dict(os.environ)
    env.setdefault(PROCESSES_ENV, str(max(1, usable_cores() // max(1, int(side_by_side)))))
    env.setdefault("XLA_FLAGS", XLA_SINGLE_THREAD)
    for key, value in SINGLE_THREAD_BLAS_ENV.items():  # one process per core is fastest
        env.setdefault(key, value)
    if gpu_processes:
        env.setdefault("XLA_PYTHON_CLIENT_MEM_FRACTION", f"{0.9 / gpu_processes:.2f}")
    return env


def jax_in_child(expression: str, default: str, timeout: float = 120.0) -> str:
    """``expression`` (over ``jax``) as printed by a fresh Python, or ``default`` when that fails.

    A child, so that the asking process (``reproduce``'s coordinator, ``plan``) neither starts JAX's
    backend nor takes GPU memory: the child runs with preallocation off and only its answer comes back.
    """
    import subprocess

    env = {**os.environ, "XLA_PYTHON_CLIENT_PREALLOCATE": "false"}
    try:
        out = subprocess.run([sys.executable, "-c", f"import jax; print({expression})"],
                             capture_output=True, text=True, timeout=timeout, env=env)
    except (OSError, subprocess.TimeoutExpired):
        return default
    lines = out.stdout.strip().splitlines()
    return lines[-1].strip() if out.returncode == 0 and lines else default


def accelerator_backend(timeout: float = 120.0) -> str:
    """JAX's default backend here (``cpu``, ``gpu``, ``tpu``), asked in a child (:func:`jax_in_child`);
    ``cpu`` when JAX fails."""
    return jax_in_child("jax.default_backend()", "cpu", timeout)


def read_status(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def last_error(log: Path) -> str:
    try:
        lines = [line for line in log.read_text(encoding="utf-8", errors="replace").splitlines() if line.strip()]
    except OSError:
        return ""
    for line in reversed(lines):
        if line.startswith("error:"):
            return line.removeprefix("error:").strip()
    return lines[-1].strip() if lines else ""
