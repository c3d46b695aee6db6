"""``motorsynergy reproduce ... --executor ray [--address ADDR]``: a plan's jobs as Ray tasks.

Each job is one Ray task (``num_cpus=1``) that starts the SAME worker process as the local executor
(:func:`~motorsynergy.experiments.jobs.worker_argv`, :func:`~motorsynergy.experiments.jobs.worker_env`,
the log and status files of :func:`~motorsynergy.experiments.jobs.job_files`), so a job behaves
the same on a cluster as on this machine, stays single-threaded, and writes the same run folders
under the same ``results`` folder. On a cluster of several machines that folder must be one every
node sees at the same path (NFS or similar; docs/reproducing.md, "Running on a Ray cluster").
Every job is submitted at once and Ray runs as many as there are free CPUs (on a local Ray started
here: ``n_jobs``); the overview counts a job as started when its task writes its status file on a node.

Lost workers. A task whose worker process or node dies is retried by Ray on another worker
(``max_retries`` = :data:`RETRIES`, on system failures only: ``retry_exceptions=False``, so a job
that fails by itself is reported, not repeated). The retried job resumes its run from the last
complete checkpoint (the pipeline's resume rules, docs/pipeline.md), so it continues rather than
restarts. The worker process is started through a tiny launcher that asks the kernel to kill it
when the task's process dies (Linux ``PR_SET_PDEATHSIG``), so an orphaned worker never keeps the
run's folder lock away from its retry. Every attempt appends ``--- attempt N on HOST`` to the job's
log.

Ctrl-C cancels the tasks (``ray.cancel``: the task passes SIGINT on to its worker, which finishes its
checkpoint and stops), waits for them, and shuts Ray down when this call started it.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.jobs import (
    JobResult,
    job_files,
    last_error,
    prepare_job,
    read_status,
    with_parent_death_signal,
    worker_argv,
    worker_env,
)
from motorsynergy.experiments.overview import Overview
from motorsynergy.experiments.parallel_collect import PROCESSES_ENV
from motorsynergy.experiments.plan import SHIPPED_PLANS, Job, Plan
from motorsynergy.fileio import atomic_write_text

__all__ = ["RETRIES", "import_ray", "run_ray", "run_task", "task_spec"]

#: How many times Ray retries a job whose worker process or node died (system failures only).
RETRIES = 3
#: Seconds a cancelled task gives its worker to finish its checkpoint before killing it.
GRACE_SECONDS = 120.0
_ATTEMPT = "--- attempt "


def import_ray() -> Any:
    """The ``ray`` module, or a clear error saying how to install it (it is an optional extra)."""
    try:
        import ray
    except ImportError as exc:
        raise MotorsynergyError("the Ray executor needs Ray, which is not installed", where="--executor ray",
                                fix="pip install 'motorsynergy[ray]' (or run with --executor local)") from exc
    return ray


# --------------------------------------------------------------------------------------------- task
def task_spec(plan: Plan, job: Job, results: str | Path, experiment: Path) -> dict[str, Any]:
    """What one task needs, as plain data with absolute paths (a cluster node has another working folder).

    A shipped plan is passed by name, since the package may be installed at another path on each node;
    a plan file of the user's is passed by its absolute path, which every node must see.
    """
    results = Path(os.path.abspath(results))
    experiment = Path(os.path.abspath(experiment))
    log, status = job_files(experiment, job)
    shipped = plan.name in SHIPPED_PLANS and _same_file(plan.path, resources.files("motorsynergy") / "plans"
                                                         / f"{plan.name}.toml")
    portable = dataclasses.replace(plan, path=Path(plan.name) if shipped else Path(os.path.abspath(plan.path)))
    return {"label": job.label, "argv": worker_argv(portable, job, results, status), "log": str(log),
            "status": str(status), "plan_file": None if shipped else str(portable.path)}


def _same_file(a: Any, b: Any) -> bool:
    try:
        return os.path.samefile(str(a), str(b))
    except OSError:
        return False


def _attempt(log: Path) -> int:
    """This attempt's number: 1 + the attempts logged since the driver's last ``===`` header."""
    try:
        lines = log.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return 1
    count = 0
    for line in reversed(lines):
        if line.startswith("=== "):
            break
        count += line.startswith(_ATTEMPT)
    return count + 1


def _not_visible(spec: Mapping[str, Any], host: str) -> str:
    """Why this node cannot run the task (the results folder or the plan file is not there), or ``""``."""
    jobs = Path(spec["log"]).parent
    if not jobs.is_dir():
        return (f"the results folder is not visible on node {host} ({jobs} is missing): --results must be a "
                "folder every node sees at the same path (e.g. NFS)")
    plan_file = spec.get("plan_file")
    if plan_file and not Path(plan_file).is_file():
        return f"the plan file {plan_file} is not visible on node {host}: put it in a folder every node sees"
    return ""


def run_task(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Body of one Ray task: run the job's worker process on this node and say how it ended.

    Returns ``{"returncode", "host", "attempt", "error"}``. A ``KeyboardInterrupt`` (``ray.cancel``)
    is passed to the worker as SIGINT; the worker has :data:`GRACE_SECONDS` to checkpoint and stop.
    """
    host = socket.gethostname()
    problem = _not_visible(spec, host)
    if problem:
        return {"returncode": 1, "host": host, "attempt": 0, "error": problem}
    log = Path(spec["log"])
    attempt = _attempt(log)
    argv = [sys.executable, *list(spec["argv"])[1:]]  # this node's Python, not the driver's path
    # tells the driver the job has started here (the worker keeps the file current from now on)
    atomic_write_text(spec["status"], json.dumps({"label": spec["label"], "state": "running", "stage": "start",
                                                  "done": 0, "total": 0, "eta": None, "values": {},
                                                  "host": host, "attempt": attempt}) + "\n")
    with open(log, "ab") as handle:
        handle.write(f"{_ATTEMPT}{attempt} on {host} at {time.strftime('%Y-%m-%d %H:%M:%S')}\n".encode())
        handle.flush()
        # several tasks share a node's GPU and none knows how many: each allocates what it uses
        # instead of JAX's 75 % up front (a CPU ignores the variable); for the same reason each collects its
        # runs one after the other, in its own process, unless the user set the number
        env = {**worker_env(), "XLA_PYTHON_CLIENT_PREALLOCATE": "false",
               PROCESSES_ENV: os.environ.get(PROCESSES_ENV, "1")}
        process = subprocess.Popen(with_parent_death_signal(argv, signal.SIGKILL), stdout=handle,
                                   stderr=subprocess.STDOUT, env=env)
        try:
            while process.poll() is None:
                time.sleep(0.5)
        except KeyboardInterrupt:
            process.send_signal(signal.SIGINT)  # the trainer finishes its checkpoint and stops
            try:
                process.wait(timeout=GRACE_SECONDS)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            raise
    return {"returncode": process.returncode, "host": host, "attempt": attempt, "error": ""}


# --------------------------------------------------------------------------------------------- driver
def _lost_worker_errors(ray: Any) -> tuple[type[BaseException], ...]:
    """Ray's errors for a task whose worker, node or result was lost (after its retries)."""
    names = ("WorkerCrashedError", "NodeDiedError", "LocalRayletDiedError", "ObjectLostError", "OwnerDiedError",
             "RaySystemError", "OutOfMemoryError")
    return tuple(getattr(ray.exceptions, n) for n in names if isinstance(getattr(ray.exceptions, n, None), type))


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return str(number)


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[0] if lines else ''}"


def _result(ray: Any, ref: Any, job: Job, started: float, log: Path, retries: int) -> JobResult:
    seconds = time.time() - started
    try:
        out = ray.get(ref)
    except _lost_worker_errors(ray) as exc:
        return JobResult(job, 1, seconds, log, f"its worker was lost and Ray's {retries} retries ran out "
                         f"(each attempt resumed from the last checkpoint): {_first_line(exc)}")
    except ray.exceptions.RayError as exc:  # run_task itself raised (a bug): not retried
        return JobResult(job, 1, seconds, log, f"the Ray task failed: {_first_line(exc)}")
    code = int(out["returncode"])
    if code == 0:
        return JobResult(job, code, seconds, log)
    if code < 0:  # e.g. the kernel's out-of-memory killer: the last log line would not say why
        error = f"the worker was killed by signal {_signal_name(-code)}"
    else:
        error = out.get("error") or last_error(log) or f"exit status {code}"
    return JobResult(job, code, seconds, log, error)


def _cancel(ray: Any, running: Mapping[Any, Any], grace: float) -> None:
    """Cancel every running task, give the workers ``grace`` seconds to checkpoint, then force the rest."""
    refs = list(running)
    for ref in refs:
        ray.cancel(ref)
    try:
        _, pending = ray.wait(refs, num_returns=len(refs), timeout=grace) if refs else ([], [])
    except KeyboardInterrupt:
        pending = refs
    for ref in pending:
        ray.cancel(ref, force=True)


@dataclasses.dataclass
class _Task:
    job: Job
    log: Path
    status: Path
    submitted: float
    started: float | None = None


def run_ray(plan: Plan, jobs: Sequence[Job], results: str | Path, experiment: Path, n_jobs: int,
            overview: Overview, *, address: str | None = None, poll: float = 1.0,
            retries: int = RETRIES) -> list[JobResult]:
    """Run ``jobs`` as Ray tasks until all have ended (or Ctrl-C); returns what ``run_local`` returns.

    ``address``: an existing cluster (``"auto"`` or ``HOST:PORT``, as ``ray start`` printed), whose
    free CPUs decide how many jobs run at a time (every job is submitted at once; Ray queues them);
    without one, a local Ray with ``num_cpus = n_jobs`` is started, and shut down at the end. When Ray
    is already initialised in this process, that Ray is used and left running. A job counts as started
    in the overview when its task starts on a node (its status file appears), not when it is queued.
    """
    ray = import_ray()
    started_here = not ray.is_initialized()
    if started_here:
        try:
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                ray.init(num_cpus=int(n_jobs), include_dashboard=False, log_to_driver=False)
        except Exception as exc:  # Ray raises plain Exception too (e.g. a node that timed out during startup)
            raise MotorsynergyError(f"cannot start or reach Ray: {_first_line(exc)}",
                                    where=f"--address {address or '(local)'}",
                                    fix="start the cluster with ray start --head and pass the address it printed "
                                        "(or auto on a cluster node); a local Ray needs a few idle seconds of CPU "
                                        "to start") from exc
    running: dict[Any, _Task] = {}
    out: list[JobResult] = []
    try:
        overview.n_workers = max(1, int(ray.cluster_resources().get("CPU", n_jobs)))  # for the overall ETA
        task = ray.remote(num_cpus=1, max_retries=int(retries), retry_exceptions=False)(run_task)
        for job in jobs:
            files = prepare_job(job, experiment, overview, out, tag=" (ray)")
            if files is None:  # as run_local: no task for a finished job
                continue
            log, status = files
            running[task.remote(task_spec(plan, job, results, experiment))] = _Task(job, log, status, time.time())
        while running:
            ready, _ = ray.wait(list(running), num_returns=len(running), timeout=poll)
            for entry in running.values():
                if entry.started is None and entry.status.exists():
                    entry.started = time.time()
                    overview.job_started(entry.job)
            overview.update({e.job.label: read_status(e.status) for e in running.values() if e.started})
            for ref in ready:
                entry = running.pop(ref)
                if entry.started is None:  # ended between two polls (or never ran)
                    entry.started = entry.submitted
                    overview.job_started(entry.job)
                result = _result(ray, ref, entry.job, entry.started, entry.log, retries)
                out.append(result)
                overview.job_finished(result)
    except KeyboardInterrupt:
        _cancel(ray, running, GRACE_SECONDS + 10.0)
        raise
    finally:
        if started_here:
            ray.shutdown()
    return out
