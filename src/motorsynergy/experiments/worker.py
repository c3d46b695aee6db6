"""The process that runs a plan's jobs: ``python -m motorsynergy.experiments.worker --plan ... --seed K``.

``motorsynergy reproduce`` runs each job in such a process, single-threaded (one per core is fastest for
these networks, docs/training.md): inside a Ray task one process per job; locally one process per worker
slot that runs job after job (``--serve``, :func:`serve`), until a job fails. The worker runs the job's train →
collect → analyze (:func:`motorsynergy.experiments.jobs.run_job`), prints its progress lines to its log,
and keeps a small JSON status file current for the live overview.
Exit status of one job: 0 done, 1 failed (the message is the last line of the log), 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import traceback
from pathlib import Path
from typing import Any

__all__ = ["StatusWriter", "main", "run_one", "serve"]


class StatusWriter:
    """``on_event`` hook of the job's :class:`Progress`: the job's stage, count and time left, as JSON.

    Written atomically, at most once a second unless the stage changes, so that the overview never
    reads half a file and the disk sees few writes.
    """

    def __init__(self, path: str | os.PathLike[str], label: str) -> None:
        self.path = Path(path)
        self.label = label
        self.last = 0.0
        self.stage = ""
        self.started = time.time()

    def write(self, **fields: Any) -> None:
        from motorsynergy.fileio import atomic_write_text

        data = {"label": self.label, "pid": os.getpid(), "started": self.started, "updated": time.time(), **fields}
        atomic_write_text(self.path, json.dumps(data, default=float) + "\n")

    def __call__(self, event: Any) -> None:
        now = time.monotonic()
        if event.stage == self.stage and now - self.last < 1.0 and event.action != "finish":
            return
        self.stage, self.last = event.stage, now
        self.write(state="running", stage=event.stage, done=event.done, total=event.total, eta=event.eta,
                   values=dict(event.values or {}), detail=event.detail)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m motorsynergy.experiments.worker",
                                     description="Run one (run, seed) job of a plan, or (--serve) the jobs "
                                                 "its coordinator sends, one after the other.")
    parser.add_argument("--serve", action="store_true",
                        help="read jobs from standard input, one JSON line each ({\"args\": [...], \"log\": "
                             "PATH}), and answer each with {\"code\": N} on standard output")
    parser.add_argument("--plan", help="plan name (paper1, ...) or TOML file")
    parser.add_argument("--scale")
    parser.add_argument("--run", help="the run's name in the plan")
    parser.add_argument("--seed", type=int)
    parser.add_argument("--vmap-seeds", action="store_true", help="the run's job that trains all its seeds")
    parser.add_argument("--results")
    parser.add_argument("--status", help="JSON status file to keep current")
    from motorsynergy.rl.common.config import LEARNER_STATES

    parser.add_argument("--learner-state", choices=LEARNER_STATES, default=None,
                        help="the learner state's layout, replacing the plan's (reproduce --learner-state)")
    return parser


def _job_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    args = parser.parse_args(argv)
    if not args.serve:
        missing = [f"--{name}" for name in ("plan", "scale", "run", "seed", "results")
                   if getattr(args, name) is None]
        if missing:
            parser.error(f"the following arguments are required: {', '.join(missing)}")
    return args


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = _job_args(parser, argv)
    import signal

    # Ctrl-C stops a job cleanly even when the coordinator was started with SIGINT ignored (a shell's
    # background job, a batch system): an ignored signal is inherited, and Python then sets no handler.
    signal.signal(signal.SIGINT, signal.default_int_handler)

    from motorsynergy.rollouts.dispatch import prefer_single_threaded_xla, use_compilation_cache

    prefer_single_threaded_xla()  # before JAX starts
    use_compilation_cache()  # the plan's other jobs compiled the same programs
    if args.serve:
        return serve(parser)
    return run_one(args)


def run_one(args: argparse.Namespace) -> int:
    """Run the job ``args`` names; its exit status (0 done, 1 failed, 130 interrupted)."""
    from motorsynergy.errors import MotorsynergyError
    from motorsynergy.experiments.jobs import find_job, run_job
    from motorsynergy.experiments.plan_file import load_plan
    from motorsynergy.experiments.progress import Progress

    label = f"{args.run} seeds from {args.seed}" if args.vmap_seeds else f"{args.run} seed {args.seed}"
    status = StatusWriter(args.status, label) if args.status else None
    try:
        plan = load_plan(args.plan)
        jobs = plan.jobs(args.scale, args.results, vmap_seeds=args.vmap_seeds, learner_state=args.learner_state)
        job = find_job(jobs, args.run, args.seed)
        if status:
            status.write(state="running", stage="start", done=0, total=0, eta=None, values={}, detail="")
        run_job(job, progress=Progress(sys.stdout, on_event=status))
    except KeyboardInterrupt:
        if status:
            status.write(state="interrupted")
        print("interrupted: run the same reproduce command again to continue", flush=True)
        return 130
    except MotorsynergyError as exc:
        if status:
            status.write(state="failed", error=str(exc))
        print(f"error: {exc}", flush=True)
        return 1
    except Exception as exc:  # a bug or a crash of a library: keep the traceback in the log
        traceback.print_exc()
        if status:
            status.write(state="failed", error=f"{type(exc).__name__}: {exc}")
        print(f"error: {type(exc).__name__}: {exc}", flush=True)
        return 1
    if status:
        from motorsynergy.experiments.jobs import job_fingerprint

        status.write(state="done", fingerprint=job_fingerprint(job))
    return 0


def serve(parser: argparse.ArgumentParser) -> int:
    """Run the jobs that arrive on standard input, one after the other, in this one process.

    Why: a fresh process per job pays the interpreter, the imports and the tracing of the learner's programs
    each time, 2.5-3 s of a quick plan's 70-120 s jobs (docs/benchmarks.md, section 17); a process that
    stays keeps them. Each request is one JSON line, ``{"args": [worker arguments], "log": path}``; the
    job's output (Python's and the libraries' own, file descriptors 1 and 2) goes to ``log``, and the answer
    ``{"code": N}`` to the standard output this process was started with. A job that did not end well (1
    failed, 130 interrupted) ends the process with its code: whatever it left behind cannot reach the next
    job, which its coordinator gives to a fresh process. End of input ends it with 0.
    """
    import gc

    answers = os.fdopen(os.dup(1), "w", encoding="utf-8")
    quiet = os.open(os.devnull, os.O_WRONLY)
    _output_to(quiet)
    try:
        for line in sys.stdin:
            if not line.strip():
                continue
            request = json.loads(line)
            log = os.open(request["log"], os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
            _output_to(log)
            os.close(log)
            code = run_one(_job_args(parser, [str(a) for a in request["args"]]))
            _output_to(quiet)
            answers.write(json.dumps({"code": code}) + "\n")
            answers.flush()
            if code != 0:
                return code
            gc.collect()  # the job's replay buffer and learner, before the next one's
    except KeyboardInterrupt:  # waiting for a job when Ctrl-C came
        return 130
    return 0


def _output_to(fd: int) -> None:
    """Point this process's standard output and error (the file descriptors, for C libraries too) at ``fd``."""
    sys.stdout.flush()
    sys.stderr.flush()
    os.dup2(fd, 1)
    os.dup2(fd, 2)


if __name__ == "__main__":
    code = main()
    # Every output of the job is written, closed and renamed into place before main returns (the status file
    # last). What a normal exit adds is the interpreter's teardown of JAX, XLA and MuJoCo, during which the
    # next job cannot start on this core: 0.62 s against 0.04 s (benchmarks/bench_worker_exit.py).
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
