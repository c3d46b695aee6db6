"""The cost of jobs that train several seeds in one process (``plan --vmap-seeds``, ``reproduce --vmap-seeds``).

Such a job trains at its own speed (at 64x64 one core trains 3 vmapped seeds faster than 3 processes of
one, docs/benchmarks.md section 15), so it is a learner shape of its own, measured with all its seeds; its
evaluation and collection are every seed's.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

import pytest

from motorsynergy.experiments import cost
from motorsynergy.experiments.plan_file import load_plan
from motorsynergy.experiments.progress import format_seconds
from plan_helpers import VMAPPED_PLAN

SPEED = {"train": 400.0, "eval": 2000.0, "rollout": 5000.0, "startup": 5.0, "process": 2.0,
         "model": cost.SPEED_MODEL, "measured": 1234.0}


def _quick_hc(vmap_seeds: bool):
    return [j for j in load_plan("paper1").jobs("quick", "results", vmap_seeds=vmap_seeds) if j.run == "HC"]


def test_a_vmapped_job_is_a_shape_of_its_own_and_pays_every_seeds_evaluation_and_collection():
    (vmapped,), single = _quick_hc(True), _quick_hc(False)
    assert vmapped.all_seeds == (1, 2, 3) and len(single) == 3
    assert cost.learner_shape(vmapped) == [*cost.learner_shape(single[0]), {"seeds": 3, "seed_batching": "vmap"}]
    assert cost.speed_key(vmapped) != cost.speed_key(single[0])

    train, collect = vmapped.config.train, vmapped.config.collect
    epochs, length = int(train.epochs), int(train.epoch_length)
    grid = [e for e in range(1, epochs + 1) if e % train.checkpoint_every == 0 or e == epochs]
    collected = len([e for e in grid if e % vmapped.config.collect_every == 0])
    assert train.eval_episodes > 0 and collected > 0  # both terms count below
    by_hand = (2.0 + 5.0 + epochs * length / 400.0  # one step of the process steps every seed's env
               + 3 * epochs * train.eval_episodes * length / 2000.0
               + 3 * collected * collect.n_episodes * collect.n_steps / 5000.0)
    got, one = cost.job_cost(vmapped, SPEED), cost.job_cost(single[0], SPEED)
    assert got.seconds == pytest.approx(by_hand)
    # what is left after training: every seed's collection (reproduce's time left adds it to a training job's)
    assert got.collect_seconds == pytest.approx(3 * collected * collect.n_episodes * collect.n_steps / 5000.0)
    assert cost.job_cost(vmapped, None).collect_seconds is None
    assert got.env_steps == 3 * one.env_steps == vmapped.env_steps
    assert got.rollout_steps == 3 * one.rollout_steps and got.disk_bytes == 3 * one.disk_bytes
    assert got.checkpoints == one.checkpoints  # each seed's
    # a single-seed job's formula is the one it always was
    assert one.seconds == pytest.approx(2.0 + 5.0 + epochs * length / 400.0
                                        + epochs * train.eval_episodes * length / 2000.0
                                        + collected * collect.n_episodes * collect.n_steps / 5000.0)


def test_finished_vmapped_jobs_calibrate_their_own_shape(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    (vmapped,), single = _quick_hc(True), _quick_hc(False)
    (tmp_path / "motorsynergy").mkdir()
    keys = {cost.speed_key(vmapped), cost.speed_key(single[0])}
    (tmp_path / "motorsynergy" / "speeds.json").write_text(json.dumps({k: SPEED for k in keys}))
    estimate = cost.job_cost(vmapped, SPEED).seconds
    ratios = cost.record_observed([(vmapped, 1.25 * estimate)], workers=2)
    assert ratios == {cost.speed_key(vmapped): pytest.approx(1.25)}
    cached = cost.read_cache()
    assert cost.observed_ratio(cached[cost.speed_key(vmapped)], 2) == pytest.approx(1.25)
    assert "observed" not in cached[cost.speed_key(single[0])]  # the one-seed shape is another


def test_the_speed_of_a_vmapped_job_is_measured_with_all_its_seeds(tmp_path, monkeypatch):
    """Training and evaluation with every seed in one (vmapped) trainer; the collection with one seed's policy."""
    from motorsynergy import rl

    plan = tmp_path / "vm.toml"
    plan.write_text(VMAPPED_PLAN)
    (job,) = load_plan(plan).jobs("gpu", tmp_path, vmap_seeds=True)
    built, rates = [], []
    real_trainer, real_rate = rl.Trainer, cost._rollout_rate

    def trainer(config):
        built.append((config.seeds, config.seed_batching))
        return real_trainer(config)

    def rate(trainer, n_envs, steps):
        rates.append((trainer.seed_batch.n_seeds, n_envs))
        return real_rate(trainer, n_envs, steps)

    monkeypatch.setattr(rl, "Trainer", trainer)
    monkeypatch.setattr(cost, "_rollout_rate", rate)
    speed = cost.measure_speed(job, steps=30)
    assert built == [((1, 2), "vmap"), ((1,), "loop")]
    assert rates == [(2, 1), (1, job.config.collect.n_episodes)]
    assert all(speed[k] > 0 for k in ("train", "eval", "rollout", "startup", "process"))


def test_rollout_rate_counts_the_env_steps_of_every_seed(tmp_path, monkeypatch):
    """2 seeds x 3 envs x 10 steps in one second of CPU time: 60 env-steps/s."""
    from motorsynergy.rl import SACConfig, TrainConfig, Trainer

    trainer = Trainer(TrainConfig(env_id="Pendulum-v1", algo_config=SACConfig(hidden=(8,)), seeds=(1, 2),
                                  seed_batching="vmap", epochs=1, epoch_length=20, warmup_steps=10,
                                  batch_size=8, buffer_size=100, eval_episodes=0, results=str(tmp_path)))
    clock = {"t": 0.0}

    real_actions = trainer.seed_batch.eval_actions
    shapes = []

    def actions(obs):
        shapes.append(obs.shape)
        clock["t"] += 0.1  # ten policy calls: one second
        return real_actions(obs)

    monkeypatch.setattr(trainer.seed_batch, "eval_actions", actions)
    monkeypatch.setattr(cost.time, "process_time", lambda: clock["t"])
    rate = cost._rollout_rate(trainer, 3, 10)
    assert shapes == [(2, 3, 3)] * 11  # (seeds, envs, obs): one call for every env of every seed, + the compile
    assert rate == pytest.approx(2 * 3 * 10 / 1.0)  # the compile's call is not timed


def test_plan_costs_the_vmapped_jobs_with_their_own_speed(tmp_path):
    jobs = _quick_hc(True) + [j for j in load_plan("paper1").jobs("quick", "results", vmap_seeds=True)
                              if j.run != "HC"]
    fast = {**SPEED, "train": 800.0}
    cache = {cost.speed_key(j): fast for j in jobs}
    cache.update({cost.speed_key(j): SPEED for j in load_plan("paper1").jobs("quick", "results")})
    (tmp_path / "motorsynergy").mkdir()
    (tmp_path / "motorsynergy" / "speeds.json").write_text(json.dumps(cache))
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    argv = [sys.executable, "-m", "motorsynergy", "plan", "paper1", "--scale", "quick", "--jobs", "2",
            "--no-measure"]
    vmapped = subprocess.run([*argv, "--vmap-seeds"], capture_output=True, text=True, check=True, env=env).stdout
    assert "time/run" in vmapped and "4 runs, 4 jobs (one a run, its seeds vmapped), 600,000 training" in vmapped
    assert " 1,2,3 " in vmapped and "     50,000 " in vmapped  # the seeds of one job; steps are each seed's
    # two workers, job after job: only the first job of each pays a fresh process's start (7 s)
    start = fast["process"] + fast["startup"]
    total = sum(cost.job_cost(j, fast).seconds for j in jobs) - (len(jobs) - 2) * start
    assert f"about {format_seconds(total / 2)} of jobs on this machine" in vmapped
    assert "vmapped in it (reproduce --vmap-seeds)" in vmapped
    looped = subprocess.run(argv, capture_output=True, text=True, check=True, env=env).stdout
    assert "time/seed" in looped and "12 jobs, 600,000" in looped and "vmapped in it" not in looped


def test_a_vmapped_job_without_a_measured_speed_has_no_estimate(tmp_path, monkeypatch):
    """Never the one-seed speed posing as the vmapped one."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    (tmp_path / "motorsynergy").mkdir()
    single = load_plan("paper1").jobs("quick", "results")
    (tmp_path / "motorsynergy" / "speeds.json").write_text(json.dumps({cost.speed_key(j): SPEED for j in single}))
    costs = cost.plan_costs(load_plan("paper1"), "quick", measure=False, vmap_seeds=True)
    assert len(costs) == 4 and all(c.seconds is None for c in costs)
    from motorsynergy.experiments.schedule import cached_estimates

    vmapped = load_plan("paper1").jobs("quick", "results", vmap_seeds=True)
    assert cached_estimates(vmapped) == {}
    assert len(cached_estimates(single)) == 12
    looped = [dataclasses.replace(j, config=dataclasses.replace(
        j.config, train=dataclasses.replace(j.config.train, seed_batching="loop"))) for j in vmapped]
    assert cost.speed_key(looped[0]) != cost.speed_key(vmapped[0])  # looping several seeds is another speed
