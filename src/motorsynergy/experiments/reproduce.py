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

Executors: ``local`` (subprocesses on this machine) and ``ray`` (:mod:`motorsynergy.experiments.ray_executor`,
an existing Ray cluster; a lost worker's job is retried elsewhere and resumes from its checkpoint).
"""

from __future__ import annotations

import dataclasses
import json
import os
import shlex
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.plan import Job, Plan, load_plan, run_slug
from motorsynergy.experiments.progress import Progress, format_seconds

__all__ = ["JOB_STAGES", "JobResult", "ReproduceResult", "find_job", "finish_plan", "reproduce", "run_job",
           "select_jobs"]

#: The stages of one job; summarize and report run once for the whole plan, after every job.
JOB_STAGES = ("train", "collect", "analyze")
#: Environment of a job process: single-threaded XLA and BLAS (one process per core is fastest).
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def run_job(job: Job, progress: Progress | None = None) -> Any:
    """Train, collect and analyse one (run, seed); the caller holds the experiment's lock."""
    from motorsynergy.experiments.pipeline import run_pipeline

    config = dataclasses.replace(job.config, stages=JOB_STAGES)
    return run_pipeline(config, progress=progress, lock=False)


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
    run = job.run_dir
    if not all((run / name).is_file() for name in ("synergy.csv", "checkpoints.csv", "run.json")):
        return False  # checkpoints.csv: written by this version's analysis (an older one is analysed again)
    try:
        return read_run_json(run).get("status") == "complete"
    except MotorsynergyError:
        return False


def skip_finished(job: Job, status: Path, log: Path, overview: Overview, out: list[JobResult]) -> bool:
    """Report ``job`` as done without starting it when it :func:`finished_earlier` (for every executor)."""
    if not finished_earlier(job, status):
        return False
    overview.job_started(job, quiet=True)
    result = JobResult(job, 0, 0.0, log, skipped=True)
    out.append(result)
    overview.job_finished(result)
    return True


def find_job(jobs: Sequence[Job], run: str, seed: int) -> Job:
    for job in jobs:
        if job.run == run and job.seed == int(seed):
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
        matches = [j for j in jobs if j.run == run and (not seed or str(j.seed) == seed)]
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

    @property
    def ok(self) -> bool:
        return self.returncode == 0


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


def _slug(text: str) -> str:
    return run_slug(text)


def jobs_dir(experiment: Path) -> Path:
    """Where the jobs' logs and status files go: ``<experiment>/jobs``."""
    return experiment / "jobs"


def job_files(experiment: Path, job: Job) -> tuple[Path, Path]:
    """The log and the status file of ``job``."""
    stem = f"{_slug(job.run)}-seed-{job.seed}"
    return jobs_dir(experiment) / f"{stem}.log", jobs_dir(experiment) / f"{stem}.json"


def worker_argv(plan: Plan, job: Job, results: str | Path, status: Path) -> list[str]:
    """The command line of the process that runs ``job``."""
    return [sys.executable, "-m", "motorsynergy.experiments.worker", "--plan", str(plan.path), "--scale",
            job.scale, "--run", job.run, "--seed", str(job.seed), "--results", str(results),
            "--status", str(status)]


def retry_command(source: str, job: Job, results: str | Path, executor: str = "local",
                  address: str | None = None) -> str:
    """The command that runs ``job`` again (alone, on the same executor), for the failure list."""
    argv = ["motorsynergy", "reproduce", source, "--scale", job.scale, "--results", str(results),
            "--only", f"{job.run}:{job.seed}"]
    if executor != "local":
        argv += ["--executor", executor] + (["--address", address] if address else [])
    return shlex.join(argv)


def worker_env() -> dict[str, str]:
    from motorsynergy.rollouts.dispatch import XLA_SINGLE_THREAD

    env = dict(os.environ)
    env.setdefault("XLA_FLAGS", XLA_SINGLE_THREAD)
    for key, value in SINGLE_THREAD_ENV.items():
        env.setdefault(key, value)
    return env


# --------------------------------------------------------------------------------------------- overview
class Overview:
    """One live view of every job: a line per running job (stage, bar, time left) and an overall ETA.

    On a terminal the block is redrawn in place (ANSI); in a log file it prints a line when a job
    starts or ends and a summary line every ``every`` seconds, so a long plan prints a few hundred
    lines, not thousands.
    """

    def __init__(self, title: str, jobs: Sequence[Job], n_workers: int, stream: TextIO | None = None,
                 *, every: float = 60.0, tty: bool | None = None) -> None:
        self.title = title
        self.jobs = list(jobs)
        self.n_workers = max(1, n_workers)
        self.stream = stream
        self.tty = bool(getattr(stream, "isatty", lambda: False)()) if tty is None else tty
        self.every = every
        self.status: dict[str, dict[str, Any]] = {}
        self.started: dict[str, float] = {}
        self.finished: dict[str, JobResult] = {}
        self.drawn = 0
        self.last_line = 0.0

    # events from the executor
    def job_started(self, job: Job, quiet: bool = False) -> None:
        self.started[job.label] = time.time()
        if not quiet:
            self._line(f"start  {job.label}")

    def job_finished(self, result: JobResult) -> None:
        self.finished[result.job.label] = result
        if result.skipped:
            self._line(f"done   {result.job.label} (finished earlier)")
            return
        word = "done  " if result.ok else "FAILED"
        tail = f"  {result.error}" if result.error else ""
        self._line(f"{word} {result.job.label} in {format_seconds(result.seconds)}{tail}")

    def update(self, statuses: dict[str, dict[str, Any]]) -> None:
        self.status.update(statuses)
        if self.tty:
            self._redraw()
        elif time.time() - self.last_line >= self.every:
            self._line(self.header())

    # text
    def seconds_per_step(self) -> float | None:
        done = [r for r in self.finished.values() if r.ok and not r.skipped and r.seconds > 30]
        if done:
            return sum(r.seconds for r in done) / sum(r.job.env_steps for r in done)
        rates = []
        for label, start in self.started.items():
            status = self.status.get(label, {})
            job = next((j for j in self.jobs if j.label == label), None)
            if job and status.get("stage") == "train" and status.get("eta") is not None:
                rates.append((time.time() - start + float(status["eta"])) / job.env_steps)
        return sum(rates) / len(rates) if rates else None

    def eta(self) -> float | None:
        rate = self.seconds_per_step()
        if rate is None:
            return None
        running = [j for j in self.jobs if j.label in self.started and j.label not in self.finished]
        queued = [j for j in self.jobs if j.label not in self.started]
        left = sum(float(self.status.get(j.label, {}).get("eta") or 0.0) for j in running)
        left += sum(j.env_steps * rate for j in queued)
        return left / self.n_workers

    def header(self) -> str:
        done = sum(r.ok for r in self.finished.values())
        failed = len(self.finished) - done
        running = len(self.started) - len(self.finished)
        queued = len(self.jobs) - len(self.started)
        eta = self.eta()
        left = f" — about {format_seconds(eta)} left" if eta is not None else ""
        return (f"[reproduce] {self.title}: {done}/{len(self.jobs)} done, {running} running, {queued} queued, "
                f"{failed} failed{left}")

    def job_line(self, job: Job) -> str:
        status = self.status.get(job.label, {})
        stage = status.get("stage", "start")
        done, total = int(status.get("done") or 0), int(status.get("total") or 0)
        bar = ""
        if total:
            filled = round(20 * done / total)
            bar = f" [{'#' * filled}{'.' * (20 - filled)}] {done}/{total}"
        eta = status.get("eta")
        left = f"  ~{format_seconds(float(eta))} left" if eta is not None else ""
        values = "".join(f"  {k} {float(v):.4g}" for k, v in (status.get("values") or {}).items())
        return f"  {job.label:<32} {stage:<8}{bar}{left}{values}"

    def _line(self, text: str) -> None:
        self.last_line = time.time()
        if self.stream is None:
            return
        if self.tty:
            self._clear()
        print(text, file=self.stream, flush=True)
        if self.tty:
            self._redraw()

    def _clear(self) -> None:
        if self.drawn and self.stream is not None:
            self.stream.write(f"\x1b[{self.drawn}F\x1b[J")
            self.drawn = 0

    def _redraw(self) -> None:
        if self.stream is None:
            return
        self._clear()
        running = [j for j in self.jobs if j.label in self.started and j.label not in self.finished]
        lines = [self.header()] + [self.job_line(j) for j in running]
        self.stream.write("\n".join(lines) + "\n")
        self.stream.flush()
        self.drawn = len(lines)

    def close(self) -> None:
        if self.tty:
            self._clear()
        if self.stream is not None:
            print(self.header(), file=self.stream, flush=True)


def read_status(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def _last_error(log: Path) -> str:
    try:
        lines = [line for line in log.read_text(encoding="utf-8", errors="replace").splitlines() if line.strip()]
    except OSError:
        return ""
    for line in reversed(lines):
        if line.startswith("error:"):
            return line.removeprefix("error:").strip()
    return lines[-1].strip() if lines else ""


# --------------------------------------------------------------------------------------------- local
#: What a worker's trainer prints when a signal reached it (rl.common.loop).
_SIGNAL_SEEN = "finishing this epoch, then writing a resumable checkpoint"


def _stop_workers(workers: Sequence[tuple[subprocess.Popen[bytes], Path]], *, grace: float = 3.0,
                  timeout: float = 120.0) -> None:
    """Stop running workers so that each writes a resumable checkpoint first.

    A Ctrl-C on the terminal reaches every worker already (one process group); a second SIGINT
    would abort a worker without its checkpoint. So wait ``grace`` seconds, send SIGINT only to the
    workers whose log does not show the signal, then wait for all (killing any after ``timeout``).
    """
    import signal

    time.sleep(grace)
    for process, log in workers:
        if process.poll() is None:
            try:
                text = log.read_text(encoding="utf-8", errors="replace")
                seen = _SIGNAL_SEEN in text.rsplit("\n=== ", 1)[-1]  # this attempt's part of the log
            except OSError:
                seen = False
            if not seen:
                process.send_signal(signal.SIGINT)
    for process, _ in workers:
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()


def run_local(plan: Plan, jobs: Sequence[Job], results: str | Path, experiment: Path, n_jobs: int,
              overview: Overview, *, poll: float = 1.0) -> list[JobResult]:
    """Run ``jobs`` as subprocesses, ``n_jobs`` at a time, until all have ended (or Ctrl-C)."""
    queue = list(jobs)
    running: dict[str, tuple[Job, subprocess.Popen[bytes], float, Path, Path, Any]] = {}
    out: list[JobResult] = []
    env = worker_env()
    try:
        while queue or running:
            while queue and len(running) < n_jobs:
                job = queue.pop(0)
                log, status = job_files(experiment, job)
                if skip_finished(job, status, log, overview, out):
                    continue
                log.parent.mkdir(parents=True, exist_ok=True)
                status.unlink(missing_ok=True)
                handle = open(log, "ab")
                handle.write(f"\n=== {time.strftime('%Y-%m-%d %H:%M:%S')} {job.label}\n".encode())
                handle.flush()
                process = subprocess.Popen(worker_argv(plan, job, results, status), stdout=handle,
                                           stderr=subprocess.STDOUT, env=env)
                running[job.label] = (job, process, time.time(), log, status, handle)
                overview.job_started(job)
            time.sleep(poll)
            overview.update({label: read_status(entry[4]) for label, entry in running.items()})
            for label in list(running):
                job, process, started, log, status, handle = running[label]
                if process.poll() is None:
                    continue
                handle.close()
                del running[label]
                result = JobResult(job, process.returncode, time.time() - started, log,
                                   "" if process.returncode == 0 else _last_error(log))
                out.append(result)
                overview.job_finished(result)
    except KeyboardInterrupt:
        _stop_workers([(entry[1], entry[3]) for entry in running.values()])
        for entry in running.values():
            entry[5].close()
        raise
    return out


# --------------------------------------------------------------------------------------------- finish
def finish_plan(plan: Plan, scale: str, results: str | Path, progress: Progress | None = None) -> dict[str, Any]:
    """Summarise the experiment, write its report, draw the plan's group figures and test its claims."""
    from motorsynergy.experiments.analyze import summarize_stage
    from motorsynergy.experiments.claims_report import write_claims
    from motorsynergy.experiments.report import report_stage

    progress = progress or Progress()
    experiment = Path(results) / plan.experiment(scale)
    summary, _ = summarize_stage(experiment, progress=progress)
    report, _ = report_stage(experiment, progress=progress)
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
            path = experiment / "groups" / _slug(group.name) / f"{kind}.png"
            path.parent.mkdir(parents=True, exist_ok=True)
            save_figure(fig, path)
            import matplotlib.pyplot as plt

            plt.close(fig)
            written.append(path)
    return written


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
) -> ReproduceResult:
    """Run every job of ``source`` at ``scale`` (``jobs`` at a time), then finish the plan.

    Holds the experiment's lock for the whole call. Returns every job's result; the plan is
    finished (summary, report, figures, claims) only when every selected job succeeded.
    """
    from motorsynergy.fileio import folder_lock

    started = time.perf_counter()
    plan = load_plan(source)
    all_jobs = plan.jobs(scale, results)
    selected = select_jobs(all_jobs, only)
    experiment = Path(results) / plan.experiment(scale)
    if int(jobs) < 1:
        raise MotorsynergyError(f"--jobs must be >= 1, got {jobs}", where="--jobs", fix="e.g. --jobs 2")
    out = ReproduceResult(experiment)
    with folder_lock(experiment, what=f"experiment {experiment}"):
        overview = Overview(f"{plan.name} at scale {scale!r}", selected, int(jobs), stream, tty=tty)
        if runner is None:
            if executor == "local":
                runner = run_local
            elif executor == "ray":
                from motorsynergy.experiments.ray_executor import run_ray

                def runner(*args: Any, **kwargs: Any) -> list[JobResult]:
                    return run_ray(*args, address=address, **kwargs)
            else:
                raise MotorsynergyError(f"unknown executor {executor!r}", where="--executor",
                                        fix="use local or ray")
        out.results = runner(plan, selected, results, experiment, int(jobs), overview)
        overview.close()
        progress = Progress(stream)
        for failure in out.failures:
            progress.emit_line("reproduce", "failed", f"{failure.job.label}: {failure.error or 'see the log'}"
                               f" (log {failure.log}); retry: "
                               f"{retry_command(str(source), failure.job, results, executor, address)}")
        if not out.failures and len(selected) == len(all_jobs):
            finished = finish_plan(plan, scale, results, progress)
            out.report, out.claims, out.figures = finished["report"], finished["claims"], finished["figures"]
        elif not out.failures:
            progress.emit_line("reproduce", plan.experiment(scale),
                               "the selected jobs are done; run without --only to finish the plan")
    out.seconds = time.perf_counter() - started
    return out
