"""What a plan costs: env steps, hours at this machine's measured speed, and disk, per run and in total.

Speed is *measured*, not assumed: for each distinct learner shape of the plan (algorithm,
hidden widths, batch, precision, observation and action sizes) a short training loop is timed on this machine (one
single-threaded process, after the JIT compile), and the result is cached in
``$XDG_CACHE_HOME/motorsynergy/speeds.json`` (default ``~/.cache``) under this machine's CPU, JAX
backend and versions, so ``plan`` is instant the second time. ``--no-measure`` uses the cache only,
and says which runs have no measurement.

Time of one job (one seed), with ``t_process`` the start of its process (the imports and JAX's backend,
measured in a fresh Python), ``t_start`` the measured start-up (building the envs and the learner,
compiling the learning call), ``r_train`` the training env-steps/s, ``r_eval`` the evaluation env-steps/s
(one episode per policy call) and ``r_collect`` the collection env-steps/s (``collect.n_episodes``
episodes per policy call)::

    t = t_process + t_start + epochs * epoch_length / r_train + epochs * eval_episodes * epoch_length / r_eval
        + collected checkpoints * n_episodes * n_steps / r_collect

All are measured as **CPU time** of one single-threaded process, not wall time: a job of ``reproduce``
gets one core, so its wall time is its CPU time when the cores are busy with jobs, and a measurement
taken while the machine was loaded does not then predict slow jobs on an idle one. ``n_steps`` is the
rollout length: an upper bound for tasks that can terminate early. On a CPU the jobs run one per core
(``--jobs N``): wall time ≈ the job-hours / N. A local worker runs job after job in one process
(docs/reproducing.md, "Workers run job after job"), so a job after the first of its worker pays no
``t_process`` and almost no ``t_start`` (0.9-1.7 s of start-up, analysis and end against 3.0-4.3 s in a fresh
process, docs/benchmarks.md, section 17): a plan's job seconds count the start of its N longest jobs, one per
worker, and not of the others (:func:`with_reused_workers`).

A job of several seeds in one process (``reproduce --vmap-seeds``, and a GPU scale on a GPU) is a shape
of its own, measured with all its seeds (their count and ``seed_batching`` are part of the key): at 64x64
one core trained 3 vmapped seeds 0.8-2.0x as fast as 3 processes of one, 8 seeds 1.2-2.5x
(docs/benchmarks.md, section 15), which a single-seed measurement cannot know. ``r_train`` is then the
process's env-steps/s of each seed (one step steps every seed's env), ``r_eval`` its env-steps/s over the
seeds' evaluation envs stepped together, and the evaluation and collection steps are every seed's::

    t = t_process + t_start + epochs * epoch_length / r_train
        + seeds * (epochs * eval_episodes * epoch_length / r_eval + collected * n_episodes * n_steps / r_collect)

On a GPU that measurement is cached under the GPU's name; none was made here (docs/reproducing.md).

One short measurement is at the mercy of a shared machine's drift (two processes started one after the
other trained at 290 and 400 env-steps/s on the project's VM), so ``reproduce`` records, per shape, what
its finished jobs really took over this estimate with N jobs side by side (:func:`record_observed`), and
later estimates for N workers are multiplied by that ratio (:func:`observed_ratio`; ``JobCost.scaled_by``).
Neither holds for long on a shared machine: the project's VM ran the same jobs 1.5x faster than 1.8 hours
before, with the same matmul rate (docs/benchmarks.md, section 11), and a fresh measurement then predicted
them within 1.18x. So ``plan`` prints how old its speeds are, measures them again on request
(``--remeasure``), and on its own once the newest evidence of a shape (its measurement, or the ratio
recorded against it) is older than :data:`MAX_SPEED_AGE_S`, a day.

Disk of one job ≈ the checkpoints' learner states (parameters, target networks and Adam moments:
about 6 copies of the parameters, float32) + one replay buffer (exact resume keeps the newest
only: ``steps * (2 obs + act + 3) * 4`` bytes) + the rollouts (``n_episodes * n_steps *
(2 obs + 3 act + 24) * 4`` bytes per checkpoint, stored without compression: float64 observations, float32
actions, float64 applied actions and about 12 float64 info terms). Measured on Paper 1's quick runs: 41 MB per
HalfCheetah run (checkpoints 12 MB, rollouts 10 x 3.05 MB), estimated 43 MB.
"""

from __future__ import annotations

import functools
import itertools
import json
import os
import platform
import time
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from motorsynergy.experiments.plan import Job, Plan

__all__ = ["MAX_SPEED_AGE_S", "SPEED_MODEL", "JobCost", "cache_path", "cpu_model", "job_cost", "learner_shape",
           "measure_speed", "observed_ratio", "plan_costs",
           "plan_job_seconds", "read_cache", "record_observed", "speed_age",
           "speed_key", "with_reused_workers", "write_cache"]

#: Parameter copies in a checkpoint's learner state (online, target, two Adam moments, policy, slack).
_PARAM_COPIES = 6


@dataclass(frozen=True)
class JobCost:
    job: Job
    env_steps: int
    """Training env steps (= gradient steps), over every seed of the job."""
    rollout_steps: int
    """Evaluation and collection env steps (no gradient step), over every seed of the job."""
    checkpoints: int
    """Checkpoints of each seed."""
    seconds: float | None
    """Estimated seconds on one core; None when this machine has no measured speed for the job's shape."""
    disk_bytes: int
    scaled_by: float | None = None
    """The ratio ``seconds`` was multiplied by: what earlier jobs of this shape really took over this
    measurement's estimate, with as many jobs side by side (:func:`record_observed`); None if none."""
    speed_age_s: float | None = None
    """Seconds since the newest evidence of the speed behind ``seconds`` (:func:`speed_age`); None if unknown."""
    collect_seconds: float | None = None
    """The part of ``seconds`` after training, its collection (scaled as ``seconds``): what a job still has
    to do once its training stage's own time left has run out (``reproduce``'s overall time left)."""
    start_seconds: float | None = None
    """The part of ``seconds`` that a fresh process pays before the job's own work, ``t_process + t_start``
    (scaled as ``seconds``): a job given to a local worker that ran one before pays almost none of it
    (:func:`with_reused_workers`)."""

    @property
    def reused_seconds(self) -> float | None:
        """``seconds`` without the fresh process's start: the job in a worker that ran one before."""
        return None if self.seconds is None else self.seconds - (self.start_seconds or 0.0)


def cache_path() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "motorsynergy" / "speeds.json"


@functools.cache
def _machine() -> str:
    """``platform:device kind:CPU model:jax-version``, the machine part of a cache key.

    The device is asked in a child process (:func:`~motorsynergy.experiments.jobs.jax_in_child`, once
    per process): starting JAX's backend here would make ``reproduce --jobs auto``'s coordinator take
    most of a GPU's memory for the whole plan. ``unknown:`` when the child fails.
    """
    from importlib.metadata import version

    from motorsynergy.experiments.jobs import jax_in_child

    device = jax_in_child("jax.devices()[0].platform + ':' + str(getattr(jax.devices()[0], 'device_kind', ''))",
                          "unknown:")
    return f"{device}:{cpu_model()}:jax-{version('jax')}"


def cpu_model() -> str:
    """This machine's CPU model as /proc/cpuinfo names it (``platform.processor()`` where there is none)."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return platform.processor()
    return next((line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")), "")


def _dims(job: Job) -> tuple[int, int]:
    """Observation and action sizes of ``job``'s env (built once per env id and keywords, not per job)."""
    train = job.config.train
    return _env_dims(train.env_id, json.dumps(dict(train.env_kwargs), sort_keys=True, default=str))


@functools.cache
def _env_dims(env_id: str, env_kwargs: str) -> tuple[int, int]:
    from motorsynergy.tasks import make

    env = make(env_id, **json.loads(env_kwargs))
    try:
        return int(env.observation_space.shape[0]), int(env.action_space.shape[0])
    finally:
        env.close()


def speed_key(job: Job) -> str:
    """The cache key of a job's learner shape on this machine: algorithm, widths, batch, precision, dims.

    The update is what costs (docs/training.md: arithmetic-bound), so envs of the same observation
    and action sizes share one measurement (the paper envs step 5-25 thousand times a second alone).
    """
    return json.dumps([_machine(), *learner_shape(job)])


def learner_shape(job: Job) -> list[Any]:
    """The learner shape part of :func:`speed_key`: algorithm, widths, batch, precision, dims."""
    train = job.config.train
    algo_config = train.algo_config
    hidden = list(getattr(algo_config, "hidden", ()))
    dtype = getattr(algo_config, "matmul_dtype", "float32")
    shape: list[Any] = [train.algo, hidden, int(train.batch_size), dtype, *_dims(job)]
    if job.vmapped:  # several seeds a process train at another speed (the module docstring)
        shape.append({"seeds": len(job.all_seeds), "seed_batching": str(train.seed_batching)})
    if train.learner_state != "leaves":  # a flat learner state trains at another speed (TrainConfig)
        shape.append({"learner_state": str(train.learner_state)})
    return shape


def read_cache() -> dict[str, Any]:
    try:
        return json.loads(cache_path().read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def write_cache(cache: dict[str, Any]) -> None:
    from motorsynergy.fileio import atomic_write_text

    path = cache_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(cache, indent=1, sort_keys=True) + "\n")


#: Version of the measured quantities; a cached entry of another version is measured again
#: (3: ``process``, a job process's own start-up, is measured apart).
SPEED_MODEL = 3

#: Seconds after which :func:`plan_costs` measures a shape again by itself: a day. Drift within that time
#: is the user's call (``plan --remeasure``); the module's docstring says why.
MAX_SPEED_AGE_S = 24 * 3600.0


def speed_age(speed: dict[str, Any] | None) -> float | None:
    """Seconds since the newest evidence of a cached speed: its measurement, or the ratio a ``reproduce``
    recorded against that measurement; ``None`` for an entry without a time."""
    if not isinstance(speed, dict) or not isinstance(speed.get("measured"), int | float):
        return None
    newest = float(speed["measured"])
    observed = speed.get("observed")
    if isinstance(observed, dict) and observed.get("for") == speed["measured"]:
        newest = max(newest, float(observed.get("recorded") or newest))
    return time.time() - newest


#: What a job's process imports before its pipeline starts (measured by :func:`_process_start`).
_WORKER_IMPORTS = ("import jax, motorsynergy.experiments.pipeline, motorsynergy.rl.sac.algorithm, "
                   "motorsynergy.rl.td3.algorithm; jax.devices()")


def _process_start() -> float:
    """CPU seconds of a fresh Python that imports what a job's worker imports and starts JAX's backend.

    The in-process start-up of :func:`measure_speed` begins after the imports, which a job's own
    process pays again (3-4 s here: a twentieth of a quick job, a third of a smoke one).
    """
    import subprocess
    import sys

    from motorsynergy.experiments.jobs import worker_env

    before = os.times()
    subprocess.run([sys.executable, "-c", _WORKER_IMPORTS], check=False, capture_output=True,
                   env={**worker_env(), "XLA_PYTHON_CLIENT_PREALLOCATE": "false"}, timeout=300)
    after = os.times()
    return (after.children_user + after.children_system) - (before.children_user + before.children_system)


def _rollout_rate(trainer: Any, n_envs: int, steps: int) -> float:
    """CPU env-steps/s of ``n_envs`` envs per seed of ``trainer``, all stepped together by one deterministic
    policy call per step (as the evaluation steps every seed's envs), counted over every seed's envs."""
    import numpy as np

    from motorsynergy.rl.common.envs import make_env, to_env_action

    config, n_seeds = trainer.config, trainer.seed_batch.n_seeds
    envs = [[make_env(config.env_id, config.env_kwargs) for _ in range(n_envs)] for _ in range(n_seeds)]
    obs = np.stack([[np.asarray(e.reset(seed=i)[0], np.float32) for i, e in enumerate(row)] for row in envs])
    trainer.seed_batch.eval_actions(obs)  # compile
    started = time.process_time()
    for _ in range(steps):
        actions = trainer.seed_batch.eval_actions(obs)
        for k, row in enumerate(envs):
            for i, env in enumerate(row):
                o, _, term, trunc, _ = env.step(to_env_action(actions[k, i], trainer.spec))
                obs[k, i] = env.reset(seed=i)[0] if term or trunc else o
    for env in (e for row in envs for e in row):
        env.close()
    return steps * n_envs * n_seeds / max(time.process_time() - started, 1e-9)


def measure_speed(job: Job, steps: int = 300) -> dict[str, float]:
    """Start-up, training, evaluation and collection speeds of ``job``'s shape, in CPU time (about 20-40 s).

    A job of several seeds is measured with all of them in one process, as it trains; its collection,
    which loads one seed's checkpoint at a time, with one seed's policy.
    """
    import dataclasses
    import tempfile

    from motorsynergy.rl import Trainer

    with tempfile.TemporaryDirectory() as tmp:
        train = dataclasses.replace(job.config.train, seeds=job.all_seeds, epochs=1, eval_episodes=0,
                                    results=tmp, experiment="speed", warmup_steps=300, resume=False,
                                    save_buffer=False)
        started = time.process_time()
        trainer = Trainer(train)
        trainer.collector.warmup(300)  # the warm-up (uniform random actions)
        trainer.collector.learn(50, trainer.seed_batch)  # the compile
        startup = time.process_time() - started
        started = time.process_time()
        trainer.collector.learn(steps, trainer.seed_batch)
        train_rate = steps / max(time.process_time() - started, 1e-9)
        eval_rate = _rollout_rate(trainer, 1, steps // 3)
        if job.vmapped:
            trainer = Trainer(dataclasses.replace(train, seeds=(job.seed,), seed_batching="loop",
                                                  experiment="speed-collect"))
        collect_rate = _rollout_rate(trainer, int(job.config.collect.n_episodes), steps // 3)
    return {"train": float(train_rate), "eval": float(eval_rate), "rollout": float(collect_rate),
            "startup": float(startup), "process": float(_process_start()), "model": SPEED_MODEL,
            "measured": time.time()}


def job_cost(job: Job, speed: dict[str, Any] | None, workers: int | None = None) -> JobCost:
    """Steps, time and disk of one job (see the module docstring for the formulas); with ``workers``,
    the time is scaled by what earlier jobs took with that many side by side (:func:`observed_ratio`)."""
    train, collect = job.config.train, job.config.collect
    epochs, length = int(train.epochs), int(train.epoch_length)
    every, collect_every = int(train.checkpoint_every), int(job.config.collect_every)
    grid = [e for e in range(1, epochs + 1) if e % every == 0 or e == epochs]
    checkpoints = len(grid)
    collected = len([e for e in grid if e % collect_every == 0])
    n_seeds = len(job.all_seeds)
    steps_per_seed = epochs * length
    eval_steps = n_seeds * epochs * int(train.eval_episodes) * length
    collect_steps = n_seeds * collected * collect.n_episodes * collect.n_steps
    seconds = collect_seconds = start_seconds = None
    if speed:
        collect_seconds = collect_steps / speed["rollout"]
        start_seconds = speed.get("process", 0.0) + speed.get("startup", 0.0)
        seconds = (start_seconds + steps_per_seed / speed["train"]
                   + eval_steps / speed.get("eval", speed["rollout"]) + collect_seconds)
    obs, act = _dims(job)
    hidden = list(getattr(train.algo_config, "hidden", (256, 256)))
    params = _mlp_params([obs, *hidden, 2 * act]) + 2 * _mlp_params([obs + act, *hidden, 1])
    disk = n_seeds * (checkpoints * _PARAM_COPIES * params * 4
                      + min(steps_per_seed, int(train.buffer_size)) * (2 * obs + act + 3) * 4
                      + collected * collect.n_episodes * collect.n_steps * (2 * obs + 3 * act + 24) * 4)
    env_steps, rollout_steps = n_seeds * steps_per_seed, eval_steps + collect_steps
    ratio = observed_ratio(speed, workers) if seconds is not None and workers is not None else None
    if ratio is not None:
        seconds *= ratio
        collect_seconds *= ratio
        start_seconds *= ratio
    return JobCost(job, env_steps, rollout_steps, checkpoints, seconds, int(disk), ratio, speed_age(speed),
                   collect_seconds, start_seconds)


def plan_job_seconds(costs: Sequence[JobCost], workers: int, *, reused: bool) -> float:
    """The job seconds of a plan run by ``workers`` workers: the sum of :func:`with_reused_workers` when they
    run job after job (``reused``), else every job's ``seconds`` (a fresh process each); unknown costs count 0."""
    if reused:
        return sum(with_reused_workers(costs, workers).values())
    return sum(float(c.seconds or 0.0) for c in costs)


def with_reused_workers(costs: Sequence[JobCost], workers: int) -> dict[str, float]:
    """Each job's seconds, by label, when ``workers`` local workers run them longest first, job after job.

    The ``workers`` longest jobs start the workers and pay a fresh process's start (``seconds``); every
    other job goes to a worker that ran one before (``reused_seconds``). Jobs without a cost are left out.
    """
    known = sorted((c for c in costs if c.seconds is not None), key=lambda c: -float(c.seconds or 0.0))
    return {c.job.label: float((c.seconds if i < int(workers) else c.reused_seconds) or 0.0)
            for i, c in enumerate(known)}


def observed_ratio(speed: dict[str, Any] | None, workers: int) -> float | None:
    """Measured over estimated seconds of the jobs of this shape a ``reproduce`` with ``workers`` jobs
    side by side recorded, if recorded against this very speed measurement (a new one starts afresh)."""
    observed = (speed or {}).get("observed")
    if not isinstance(observed, dict) or observed.get("for") != (speed or {}).get("measured"):
        return None
    if observed.get("workers") != int(workers) or not observed.get("ratio"):
        return None
    return float(observed["ratio"])


def record_observed(results: Sequence[tuple[Job, float]], workers: int, *,
                    reused: Collection[str] = ()) -> dict[str, float]:
    """Cache, per learner shape, the finished jobs' measured seconds over their estimate.

    ``results`` are (job, wall seconds of its process) of jobs that ran to the end, ``workers`` at a
    time; the jobs labelled in ``reused`` ran in a worker that had run one before, and are compared with
    their estimate without a fresh process's start (``JobCost.reused_seconds``).
    Jobs under 30 s (start-up noise) are left out; a job of several seeds is its own shape.
    The ratio folds in what one short measurement cannot see: this machine's drift between processes
    (up to 1.4x between two processes here), contention between the jobs and their evaluations. Returns
    the ratios by shape; nothing is written when no shape has a measurement.
    """
    cache = read_cache()
    sums: dict[str, list[float]] = {}
    for job, seconds in results:
        key = speed_key(job)
        speed = cache.get(key)
        if seconds < 30 or not isinstance(speed, dict) or "train" not in speed:
            continue
        cost = job_cost(job, speed)
        estimate = cost.reused_seconds if job.label in reused else cost.seconds
        if estimate:
            total = sums.setdefault(key, [0.0, 0.0, 0])
            total[0] += seconds
            total[1] += estimate
            total[2] += 1
    ratios = {}
    for key, (measured, estimated, n) in sums.items():
        ratios[key] = measured / estimated
        cache[key]["observed"] = {"ratio": ratios[key], "jobs": int(n), "workers": int(workers),
                                  "for": cache[key].get("measured"), "recorded": time.time()}
    if ratios:
        write_cache(cache)
    return ratios


def _mlp_params(widths: Sequence[int]) -> int:
    return sum((a + 1) * b for a, b in itertools.pairwise(widths))


def plan_costs(plan: Plan, scale: str, results: str | Path = "results", *, measure: bool = True,
               on_measure: Any = None, workers: int | None = None, remeasure: bool = False,
               vmap_seeds: bool = False, learner_state: str | None = None) -> list[JobCost]:
    """The cost of every job of ``plan`` at ``scale``; with ``workers``, scaled by what earlier jobs took that
    many at a time (:func:`observed_ratio`); with ``vmap_seeds``, of its jobs of one process per run
    (``reproduce --vmap-seeds``); with ``learner_state``, of its jobs with that layout (``reproduce
    --learner-state``), a learner shape of its own.

    With ``measure``, each learner shape is measured if it has no cached speed, one of another
    :data:`SPEED_MODEL`, or one older than :data:`MAX_SPEED_AGE_S` (:func:`speed_age`), and every one with
    ``remeasure``; ``on_measure(job, why)`` is called first (``why``: "" for a new shape, else the reason).
    """
    jobs = plan.jobs(scale, results, vmap_seeds=vmap_seeds, learner_state=learner_state)
    cache = read_cache()
    changed = False
    speeds: dict[str, dict[str, float] | None] = {}
    for job in jobs:
        key = speed_key(job)
        if key in speeds:
            continue
        why = ("asked for (--remeasure)" if remeasure else _stale(cache.get(key))) if key in cache else ""
        if (key not in cache or why) and measure:
            if on_measure is not None:
                on_measure(job, why)
            cache[key] = measure_speed(job)
            changed = True
        speeds[key] = cache.get(key)  # with --no-measure an older measurement (no start-up) still counts
    if changed:
        write_cache(cache)
    return [job_cost(job, speeds[speed_key(job)], workers) for job in jobs]


def _stale(speed: Any) -> str:
    """Why a cached speed must be measured again ("" if it need not)."""
    if not isinstance(speed, dict) or speed.get("model") != SPEED_MODEL:
        return "the cached one is of an older cost model"
    age = speed_age(speed)
    if age is not None and age > MAX_SPEED_AGE_S:
        return f"the cached one is {age / 3600:.0f} h old"
    return ""
