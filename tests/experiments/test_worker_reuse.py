"""A local worker runs job after job in one process (``worker --serve``): the same numbers as a process per
job, each job's output in its own log, and a job that fails or a worker that dies leaves the next job a
fresh process."""

from __future__ import annotations

import dataclasses
import io
import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments import cost
from motorsynergy.experiments.executors import local
from motorsynergy.experiments.jobs import retry_command, worker_args, worker_command, worker_env
from motorsynergy.experiments.overview import Overview
from motorsynergy.experiments.plan_file import load_plan
from plan_helpers import VMAPPED_PLAN

#: The vmapped test plan's tiny run, one process per seed, three seeds.
THREE_SEEDS = (VMAPPED_PLAN
               .replace("[scales.gpu]\nvmap_seeds = true\nseeds = [1, 2]", "[scales.tiny]\nseeds = [1, 2, 3]")
               .replace("[scales.gpu.analysis]", "[scales.tiny.analysis]"))


def _run(tmp_path: Path, name: str, *, reuse: bool, jobs=None):
    path = tmp_path / "plan.toml"
    path.write_text(THREE_SEEDS)
    plan = load_plan(path)
    results = tmp_path / name
    jobs = plan.jobs("tiny", results) if jobs is None else jobs(plan, results)
    experiment = results / plan.experiment("tiny")
    view = Overview("vm", jobs, 1, io.StringIO(), every=1e9, tty=False)
    out = local.run_local(plan, jobs, results, experiment, 1, view, poll=0.2, reuse=reuse)
    return out, experiment


def _status(experiment: Path, seed: int) -> dict:
    return json.loads((experiment / "jobs" / f"a-seed-{seed}.json").read_text())


def _outputs(experiment: Path, seed: int) -> dict[str, bytes]:
    run = experiment / "VA-Energy0-v0" / "sac" / f"seed-{seed}"
    files = [run / "synergy.csv", *sorted((run / "rollouts").glob("*.npz"))]
    return {f.name: f.read_bytes() for f in files}


def test_one_worker_runs_every_job_with_the_numbers_of_a_process_per_job(tmp_path):
    served, served_experiment = _run(tmp_path, "served", reuse=True)
    alone, alone_experiment = _run(tmp_path, "alone", reuse=False)
    assert [r.returncode for r in served] == [0, 0, 0] and [r.returncode for r in alone] == [0, 0, 0]
    assert [r.reused for r in served] == [False, True, True] and not any(r.reused for r in alone)
    assert len({_status(served_experiment, s)["pid"] for s in (1, 2, 3)}) == 1  # one process, job after job
    assert len({_status(alone_experiment, s)["pid"] for s in (1, 2, 3)}) == 3
    for seed in (1, 2, 3):
        assert _status(served_experiment, seed)["state"] == "done"
        assert _outputs(served_experiment, seed) == _outputs(alone_experiment, seed)  # bit for bit
        log = (served_experiment / "jobs" / f"a-seed-{seed}.log").read_text()
        assert f"seed-{seed}" in log and not any(f"seed-{other}" in log for other in {1, 2, 3} - {seed})


def test_a_failed_job_ends_its_worker_and_the_next_job_starts_in_a_fresh_one(tmp_path):
    def first_fails(plan, results):
        jobs = plan.jobs("tiny", results)
        return [dataclasses.replace(jobs[0], run="NOPE"), jobs[1]]  # the worker finds no job NOPE in the plan

    results, experiment = _run(tmp_path, "r", reuse=True, jobs=first_fails)
    assert results[0].returncode == 1 and "no job 'NOPE'" in results[0].error
    assert results[1].ok
    failed = json.loads((experiment / "jobs" / "nope-seed-1.json").read_text())
    assert failed["state"] == "failed" and failed["pid"] != _status(experiment, 2)["pid"]


def test_a_serving_worker_answers_on_its_own_output_and_writes_the_job_to_its_log(tmp_path):
    log = tmp_path / "job.log"
    plan = tmp_path / "plan.toml"
    plan.write_text(THREE_SEEDS)
    request = {"args": ["--plan", str(plan), "--scale", "tiny", "--run", "NOPE", "--seed", "1",
                        "--results", str(tmp_path)], "log": str(log)}
    done = subprocess.run([*worker_command(), "--serve"], input=json.dumps(request) + "\n", text=True,
                          capture_output=True, env=worker_env(), timeout=120)
    assert done.returncode == 1  # a failed job ends the worker with its code
    assert [json.loads(line) for line in done.stdout.splitlines()] == [{"code": 1}]  # nothing else there
    assert "the plan has no job 'NOPE' seed 1" in log.read_text()
    ended = subprocess.run([*worker_command(), "--serve"], input="", text=True, capture_output=True,
                           env=worker_env(), timeout=120)
    assert ended.returncode == 0 and ended.stdout == ""  # end of input: nothing to do, a clean end


def test_a_worker_that_dies_in_a_job_reports_its_signal(tmp_path):
    log = tmp_path / "job.log"
    worker = local._Worker([sys.executable, "-c", "import sys; sys.stdin.readline(); input()"], {}, log,
                           serve=True)
    path = tmp_path / "plan.toml"
    path.write_text(THREE_SEEDS)
    plan = load_plan(path)
    job = plan.jobs("tiny", tmp_path)[0]
    worker.give(plan, job, tmp_path, log, tmp_path / "status.json")
    assert local._wait_for_a_job([worker], 0.2) == []  # busy: nothing to report yet
    worker.process.send_signal(signal.SIGKILL)
    assert local._wait_for_a_job([worker], 60.0) == [worker]
    assert worker.ended_job() == -signal.SIGKILL


def _three_costs(tmp_path):
    path = tmp_path / "plan.toml"
    path.write_text(THREE_SEEDS)
    jobs = load_plan(path).jobs("tiny", tmp_path)
    speed = {"train": 100.0, "rollout": 1000.0, "eval": 500.0, "startup": 7.0, "process": 3.0}
    costs = [cost.job_cost(job, speed) for job in jobs]
    extra = (0.0, 50.0, 20.0)  # three different lengths
    return [dataclasses.replace(c, seconds=c.seconds + e) for c, e in zip(costs, extra, strict=True)]


def test_a_plan_counts_a_fresh_process_start_once_per_worker(tmp_path):
    costs = _three_costs(tmp_path)
    assert all(c.start_seconds == pytest.approx(10.0) for c in costs)  # t_process + t_start
    assert costs[0].reused_seconds == pytest.approx(costs[0].seconds - 10.0)
    by_label = cost.with_reused_workers(costs, workers=2)
    first, second, third = (c.job.label for c in costs)
    # longest first: the 2nd and 3rd jobs start the two workers, the 1st follows in one of them
    assert by_label == {second: pytest.approx(costs[1].seconds), third: pytest.approx(costs[2].seconds),
                        first: pytest.approx(costs[0].seconds - 10.0)}
    total = sum(c.seconds for c in costs)
    assert cost.plan_job_seconds(costs, 2, reused=True) == pytest.approx(total - 10.0)
    assert cost.plan_job_seconds(costs, 1, reused=True) == pytest.approx(total - 20.0)
    assert cost.plan_job_seconds(costs, 3, reused=True) == pytest.approx(total)  # a worker for each
    assert cost.plan_job_seconds(costs, 1, reused=False) == pytest.approx(total)  # a process per job


def test_a_reused_jobs_time_is_compared_with_its_estimate_without_the_start(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    path = tmp_path / "plan.toml"
    path.write_text(THREE_SEEDS.replace("epochs = 2", "epochs = 200"))  # jobs over the 30 s of start-up noise
    jobs = load_plan(path).jobs("tiny", tmp_path)
    speed = {"train": 100.0, "rollout": 1000.0, "eval": 500.0, "startup": 7.0, "process": 3.0,
             "model": cost.SPEED_MODEL, "measured": 1.0}
    cost.write_cache({cost.speed_key(jobs[0]): speed})
    estimate = cost.job_cost(jobs[0], speed)
    took = [(jobs[0], 1.5 * estimate.seconds), (jobs[1], 1.5 * estimate.reused_seconds),
            (jobs[2], 1.5 * estimate.reused_seconds)]
    ratios = cost.record_observed(took, workers=1, reused={jobs[1].label, jobs[2].label})
    assert list(ratios.values()) == [pytest.approx(1.5)]


def test_reproduce_can_lay_out_every_jobs_learner_state_flat(tmp_path):
    """``reproduce --learner-state flat``: every job's config, its worker's arguments, its retry command and its
    cost's learner shape say so, and the run trains with it (run.json)."""
    path = tmp_path / "plan.toml"
    path.write_text(THREE_SEEDS)
    plan = load_plan(path)
    assert {j.config.train.learner_state for j in plan.jobs("tiny", tmp_path)} == {"leaves"}  # the plan's
    flat = plan.jobs("tiny", tmp_path, learner_state="flat")
    assert {j.config.train.learner_state for j in flat} == {"flat"} and len(flat) == 3
    assert "--learner-state flat" in " ".join(worker_args(plan, flat[0], tmp_path, tmp_path / "s.json"))
    assert retry_command(str(path), flat[0], tmp_path).endswith("--learner-state flat")
    assert "--learner-state" not in retry_command(str(path), plan.jobs("tiny", tmp_path)[0], tmp_path)
    assert cost.learner_shape(flat[0])[-1] == {"learner_state": "flat"}  # measured as a shape of its own
    with pytest.raises(MotorsynergyError, match="learner_state must be one of 'leaves', 'flat', got 'packed'"):
        plan.jobs("tiny", tmp_path, learner_state="packed")
    results, experiment = _run(tmp_path, "flat", reuse=True,
                               jobs=lambda plan, results: plan.jobs("tiny", results, learner_state="flat")[:1])
    assert results[0].ok
    record = json.loads((experiment / "VA-Energy0-v0" / "sac" / "seed-1" / "run.json").read_text())
    assert record["config"]["learner_state"] == "flat"
