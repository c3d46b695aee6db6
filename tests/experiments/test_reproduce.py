"""Plans and ``motorsynergy reproduce``: the shipped plans hold the papers' runs, bad plans fail clearly,
the smoke scale runs end to end, a killed reproduce resumes without redoing finished runs, and two jobs never
share a run folder (the claims' statistics: experiments/test_claims.py)."""

from __future__ import annotations

import hashlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.cost import JobCost, job_cost, learner_shape, plan_costs
from motorsynergy.experiments.plan import SHIPPED_PLANS
from motorsynergy.experiments.plan_file import load_plan
from motorsynergy.experiments.progress import format_seconds
from motorsynergy.experiments.reproduce import JobResult, Overview, reproduce, select_jobs
from motorsynergy.experiments.schedule import longest_first
from plan_helpers import VMAPPED_PLAN

ROOT = Path(__file__).resolve().parents[2]


# ------------------------------------------------------------------------------------------ shipped plans
def _runs(plan, scale):
    return {(j.config.env_id, j.config.algo): j for j in plan.jobs(scale)}


@pytest.mark.parametrize("name", SHIPPED_PLANS)
def test_every_shipped_plan_validates_at_every_scale(name):
    plan = load_plan(name)
    assert {"smoke", "quick", "paper"} <= set(plan.scales)
    for scale in plan.scales:
        jobs = plan.jobs(scale)
        assert jobs and len({j.run_dir for j in jobs}) == len(jobs)  # one folder per job
        assert all(j.run_dir.parts[-4] == f"{name}-{scale}" for j in jobs)
    for group in plan.groups:
        assert set(group.runs) <= {r.name for r in plan.runs}


def test_paper1_lists_the_specified_runs():
    paper = _runs(load_plan("paper1"), "paper")
    # three cheetahs with SAC, 5 seeds x 3000 epochs, a checkpoint every 100; TD3 beside SAC on HalfCheetah
    for env in ("HalfCheetah-Energy0-v0", "HalfCheetahHeavy-Energy0-v0", "FullCheetah-Energy0-v0"):
        job = paper[(env, "sac")]
        train = job.config.train
        assert (train.epochs, train.checkpoint_every, train.epoch_length) == (3000, 100, 1000)
    assert ("HalfCheetah-Energy0-v0", "td3") in paper
    jobs = load_plan("paper1").jobs("paper")
    assert len(jobs) == 20 and sum(j.env_steps for j in jobs) == 60_000_000


def test_paper3_lists_the_specified_runs():
    plan = load_plan("paper3")
    paper = _runs(plan, "paper")
    envs = {"FullCheetahHeavy-Energy0-v4", "FullCheetahHeavy-SymlossG-v4", "FullCheetahHeavy-SymlossT-v4",
            "FullCheetahHeavy-SymlossG-v6", "FullCheetahHeavy-SymlossT-v6", "FullCheetahHeavy-MinSpringG-v4",
            "FullCheetahHeavy-ExSpringG-v4"}
    assert {env for env, _ in paper} == envs
    jobs = plan.jobs("paper")
    assert len(jobs) == 21 and sum(j.env_steps for j in jobs) == 8_400_000  # 7 conditions x 3 seeds x 400 epochs
    assert {j.config.train.checkpoint_every for j in jobs} == {20}


def test_paper2_lists_the_scripted_runs_with_their_budgets():
    paper = _runs(load_plan("paper2"), "paper")
    budgets = {"VA-Energy0-v0": 30, "VA4dof-Energy0-v0": 30, "VA6dof-Energy0-v0": 390, "VA8dof-Energy0-v0": 390,
               **{f"RealArm{n}dof-Energy0-v0": 90 for n in range(3, 8)}}
    for env, epochs in budgets.items():
        assert paper[(env, "sac")].config.epochs == epochs
    scripted = [j for j in load_plan("paper2").jobs("paper") if j.config.env_id in budgets]
    assert len(scripted) == 45 and sum(j.env_steps for j in scripted) == 6_450_000  # 45 runs, 6.45 M steps


def test_settings_resolve_defaults_scale_run_and_run_at_scale():
    plan = load_plan("paper1")
    td3 = plan.get_run("HC-TD3")
    assert plan.settings(td3, "smoke")["warmup_steps"] == 100  # [runs.smoke] beats [scales.smoke]
    assert plan.settings(td3, "smoke")["algo"] == "td3"  # the run beats [defaults]
    assert plan.settings(plan.get_run("HC"), "quick")["algo_config"] == {"hidden": [64, 64]}
    assert plan.pipeline_config(td3, "paper", "r", (1,)).train.warmup_steps is None  # TD3's own default


# ------------------------------------------------------------------------------------------ bad plans
GOOD = """[plan]
name = "mine"

[scales.tiny]
epochs = 2
checkpoint_every = 1

[[runs]]
name = "A"
env_id = "VA-Energy0-v0"
"""


def _plan(tmp_path, text):
    path = tmp_path / "plan.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(("change", "message", "line"), [
    (("checkpoint_every = 1", "checkpoint_evry = 1"), "did you mean 'checkpoint_every'", 6),
    (('env_id = "VA-Energy0-v0"', 'env_id = "VA-Energy9-v0"'), "unknown env id", 0),
    (('name = "A"', 'name = "A"\nalgo = "ppo"'), "ppo", 0),
    (("epochs = 2", "epochs = 0"), "epochs must be > 0", 0),
    (("[[runs]]", '[[groups]]\nname = "g"\nruns = ["B"]\n\n[[runs]]'), "unknown run 'B'", 10),
    (("[[runs]]", '[[groups]]\nname = "g"\nruns = ["A"]\nfigures = ["bars"]\n\n[[runs]]'),
     "unknown figure kind", 11),
    (("[[runs]]", '[[claims]]\nname = "c"\ntest = "bigger"\nmetric = "FP"\nruns = ["A"]\n\n[[runs]]'),
     "unknown test", 10),
    (("[[runs]]", '[[claims]]\nname = "c"\ntest = "positive"\nmetric = "FP"\nruns = ["A"]\nskip_checkpoints = -1'
                  '\n\n[[runs]]'), "skip_checkpoints must be", 13),
])
def test_a_bad_plan_names_file_line_and_key(tmp_path, change, message, line):
    path = _plan(tmp_path, GOOD.replace(*change))
    with pytest.raises(MotorsynergyError) as info:
        load_plan(path)
    assert message in str(info.value) and str(path) in str(info.value)
    if line:
        assert f"line {line}" in str(info.value)


def test_no_two_jobs_share_a_run_folder(tmp_path):
    twice = GOOD + '\n[[runs]]\nname = "A again"\nenv_id = "VA-Energy0-v0"\n'
    jobs = load_plan(_plan(tmp_path, twice)).jobs("tiny", tmp_path)
    assert len(jobs) == 1  # the same run listed twice is one job
    clash = twice + "epochs = 3\n"
    with pytest.raises(MotorsynergyError, match="would share the folder"):
        load_plan(_plan(tmp_path, clash)).jobs("tiny", tmp_path)


def test_select_jobs_by_run_and_seed():
    jobs = load_plan("paper3").jobs("quick")
    assert [j.seed for j in select_jobs(jobs, ["gallop 3 m/s:2"])] == [2]
    assert len(select_jobs(jobs, ["gallop 3 m/s"])) == 3
    with pytest.raises(MotorsynergyError, match="no job matches"):
        select_jobs(jobs, ["gallop 9 m/s"])


def test_a_second_reproduce_of_the_same_plan_is_refused(tmp_path):
    path = _plan(tmp_path, GOOD)
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from motorsynergy.fileio import folder_lock\n"
        f"with folder_lock({str(tmp_path / 'mine-tiny')!r}):\n    print('held', flush=True); time.sleep(60)")],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        calls = []
        with pytest.raises(MotorsynergyError, match="lock"):
            reproduce(path, "tiny", results=tmp_path, stream=None, runner=lambda *a: calls.append(a) or [])
        assert not calls  # nothing ran
    finally:
        holder.kill()
        holder.wait()


_CHILD = """
import signal, sys, time
seen = []
def on_signal(signum, frame):
    if seen:
        sys.exit(99)  # a second signal: the trainer would abort without its checkpoint
    seen.append(1)
    print("finishing this epoch, then writing a resumable checkpoint", flush=True)
signal.signal(signal.SIGINT, on_signal)
print("ready", flush=True)
while not seen:
    time.sleep(0.05)
time.sleep(0.5)
sys.exit(0)
"""


@pytest.mark.parametrize("terminal_ctrl_c", [False, True])
def test_stopping_sends_each_worker_one_interrupt(tmp_path, terminal_ctrl_c):
    from motorsynergy.experiments.reproduce import stop_workers as _stop_workers

    log = tmp_path / "job.log"
    log.write_text("\n=== earlier attempt\nfinishing this epoch, then writing a resumable checkpoint\n\n=== now\n")
    with open(log, "ab") as handle:
        child = subprocess.Popen([sys.executable, "-c", _CHILD], stdout=handle, stderr=subprocess.STDOUT)
        while "ready" not in log.read_text():
            time.sleep(0.05)
        if terminal_ctrl_c:  # the terminal's Ctrl-C reached the worker already
            child.send_signal(signal.SIGINT)
        _stop_workers([(child, log)], grace=0.3, timeout=30)
    assert child.returncode == 0  # exactly one SIGINT each time: checkpoint written, no abort


# ------------------------------------------------------------------------------------------ cost, overview
def test_job_cost_follows_its_formulas(tmp_path):
    job = load_plan(_plan(tmp_path, GOOD)).jobs("tiny", tmp_path)[0]
    cost = job_cost(job, {"train": 100.0, "rollout": 1000.0})
    assert cost.env_steps == 2000 and cost.checkpoints == 2
    rollout = 2 * 3 * 1000 + 2 * 10 * 1000  # 3 eval episodes per epoch + 10 rollouts per checkpoint
    assert cost.rollout_steps == rollout
    assert cost.seconds == pytest.approx(2000 / 100 + rollout / 1000)
    assert job_cost(job, None).seconds is None
    # start-up, and evaluation (one episode per policy call) apart from collection (ten per call)
    cost = job_cost(job, {"train": 100.0, "rollout": 1000.0, "eval": 500.0, "startup": 7.0})
    assert cost.seconds == pytest.approx(7.0 + 2000 / 100 + 2 * 3 * 1000 / 500 + 2 * 10 * 1000 / 1000)
    # and the job process's own start (imports, JAX's backend), measured apart
    cost = job_cost(job, {"train": 100.0, "rollout": 1000.0, "eval": 500.0, "startup": 7.0, "process": 3.0})
    assert cost.seconds == pytest.approx(3.0 + 7.0 + 2000 / 100 + 2 * 3 * 1000 / 500 + 2 * 10 * 1000 / 1000)


def test_a_job_process_start_is_measured_in_a_fresh_python():
    from motorsynergy.experiments.cost import _process_start

    seconds = _process_start()
    assert 0.3 < seconds < 120  # a real child's CPU time: the imports of JAX, MuJoCo and the package


def test_plan_costs_use_the_cache_without_measuring(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    costs = plan_costs(load_plan("paper3"), "quick", measure=False)
    assert len(costs) == 21 and all(isinstance(c, JobCost) and c.seconds is None for c in costs)
    out = subprocess.run([sys.executable, "-m", "motorsynergy", "plan", "paper3", "--scale", "quick",
                          "--no-measure"], capture_output=True, text=True, env={**os.environ,
                          "XDG_CACHE_HOME": str(tmp_path / "cache")}, check=True).stdout
    assert "7 runs, 21 jobs, 630,000 training env steps" in out and "no measured speed" in out
    assert "CPU: unknown" in out and "0.00 h" not in out  # no sum over the measured part posing as the cost


def test_plan_prints_a_small_plans_time_in_minutes_and_seconds(tmp_path):
    """A smoke plan of about a minute reads "44 s of jobs", not "0.01 h" (nor "0.00 h" per seed)."""
    from motorsynergy.experiments.cost import SPEED_MODEL, speed_key

    jobs = load_plan("paper1").jobs("smoke", "results")
    speed = {"train": 200.0, "eval": 2000.0, "rollout": 5000.0, "startup": 5.0, "model": SPEED_MODEL}
    cache = {speed_key(job): speed for job in jobs}
    (tmp_path / "motorsynergy").mkdir()
    (tmp_path / "motorsynergy" / "speeds.json").write_text(json.dumps(cache))
    out = subprocess.run([sys.executable, "-m", "motorsynergy", "plan", "paper1", "--scale", "smoke",
                          "--jobs", "2", "--no-measure"], capture_output=True, text=True, check=True,
                         env={**os.environ, "XDG_CACHE_HOME": str(tmp_path)}).stdout
    per_seed = [job_cost(job, speed).seconds for job in jobs]
    assert "time/seed" in out and " h " not in out.split("claims:")[0]
    # two workers, job after job: the start-up (5 s) once per worker, not for the other jobs
    assert f"about {format_seconds((sum(per_seed) - 5.0 * (len(jobs) - 2)) / 2)} of jobs on this machine" in out
    assert "the last time here" not in out
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    subprocess.run([sys.executable, "-c", "from motorsynergy.experiments.schedule import record_finish; "
                    "record_finish('paper1-smoke', 37.0)"], check=True, env=env)
    argv = [sys.executable, "-m", "motorsynergy", "plan", "paper1", "--scale", "smoke", "--jobs", "2",
            "--no-measure"]
    out = subprocess.run(argv, capture_output=True, text=True, check=True, env=env).stdout
    assert "then the summary, report, figures and claims (37 s the last time here)" in out


def test_finished_jobs_calibrate_the_next_estimate_for_the_same_measurement_and_job_count(tmp_path, monkeypatch):
    from motorsynergy.experiments.cost import SPEED_MODEL, observed_ratio, record_observed, speed_key

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    jobs = load_plan("paper1").jobs("quick", "results")
    speed = {"train": 400.0, "eval": 2000.0, "rollout": 5000.0, "startup": 5.0, "model": SPEED_MODEL,
             "measured": 1234.0}
    (tmp_path / "motorsynergy").mkdir()
    (tmp_path / "motorsynergy" / "speeds.json").write_text(json.dumps({speed_key(j): speed for j in jobs}))
    raw = {j.label: job_cost(j, speed).seconds for j in jobs}
    hc = [j for j in jobs if j.run == "HC"]
    # the HC jobs took 1.5 x their estimate, 2 side by side; one 10 s job (start-up noise) is left out
    ratios = record_observed([(j, 1.5 * raw[j.label]) for j in hc] + [(jobs[-1], 10.0)], workers=2)
    assert list(ratios.values()) == [pytest.approx(1.5)]
    cached = json.loads((tmp_path / "motorsynergy" / "speeds.json").read_text())[speed_key(hc[0])]
    assert cached["observed"]["jobs"] == 3 and observed_ratio(cached, 2) == pytest.approx(1.5)
    scaled = job_cost(hc[0], cached, workers=2)
    assert scaled.seconds == pytest.approx(1.5 * raw[hc[0].label]) and scaled.scaled_by == pytest.approx(1.5)
    assert job_cost(hc[0], cached, workers=1).seconds == pytest.approx(raw[hc[0].label])  # another count
    remeasured = {**cached, "measured": 9999.0}  # a new measurement starts afresh
    assert observed_ratio(remeasured, 2) is None
    costs = plan_costs(load_plan("paper1"), "quick", measure=False, workers=2)
    assert {c.job.run for c in costs if c.scaled_by} == {"HC", "HCheavy"}  # HCheavy shares HC's shape
    out = subprocess.run([sys.executable, "-m", "motorsynergy", "plan", "paper1", "--scale", "quick",
                          "--jobs", "2", "--no-measure"], capture_output=True, text=True, check=True,
                         env={**os.environ, "XDG_CACHE_HOME": str(tmp_path)}).stdout
    assert "scaled by 1.50: what the last reproduce's jobs" in out


def test_longest_jobs_start_first_by_the_cached_speeds(tmp_path, monkeypatch):
    """LPT order: the slowest shape's jobs first, equal estimates in plan order, nothing measured."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    jobs = load_plan("paper1").jobs("quick", tmp_path)
    labels = [j.label for j in jobs]
    assert [j.label for j in longest_first(jobs)] == labels  # no cache: all 50 000 steps, plan order kept
    by_shape: dict[str, object] = {}
    for job in jobs:  # HC and HCheavy share one shape: the first job names it
        by_shape.setdefault(json.dumps(learner_shape(job)), job)
    speeds = {"HC-TD3 seed 1": 900.0, "HC seed 1": 400.0, "FC seed 1": 100.0}
    cache = {}
    for key, job in by_shape.items():
        rate = speeds.get(job.label, 500.0)
        cache[json.dumps(["some:other:machine", *json.loads(key)])] = {"train": 1.0, "rollout": 1e9}
        cache[json.dumps(["any:" + _here_suffix(), *json.loads(key)])] = {"train": rate, "rollout": 1e9}
    (tmp_path / "cache" / "motorsynergy").mkdir(parents=True)
    (tmp_path / "cache" / "motorsynergy" / "speeds.json").write_text(json.dumps(cache))
    order = [j.label for j in longest_first(jobs)]
    assert order[:3] == ["FC seed 1", "FC seed 2", "FC seed 3"]  # this machine's entry wins over the others
    assert order[-3:] == ["HC-TD3 seed 1", "HC-TD3 seed 2", "HC-TD3 seed 3"]
    assert sorted(order) == sorted(labels)


def _here_suffix() -> str:
    from importlib.metadata import version

    from motorsynergy.experiments.cost import cpu_model

    return f"{cpu_model()}:jax-{version('jax')}"


def test_the_coordinator_starts_no_jax_backend():
    """Reading and costing a plan, and --jobs auto's cache lookup, must not start JAX's backend in the
    coordinator: on a GPU it would take most of the device's memory for the whole plan."""
    code = ("from motorsynergy.experiments.plan_file import load_plan\n"
            "from motorsynergy.experiments.schedule import longest_first\n"
            "from motorsynergy.experiments.reproduce import check_plan_jobs\n"
            "jobs = load_plan('paper1').jobs('quick', 'results')\n"
            "check_plan_jobs(jobs); longest_first(jobs)\n"
            "from motorsynergy.experiments.concurrency import choose_jobs\n"
            "choose_jobs(load_plan('paper1'), 'quick', measure=False)  # --jobs auto's cache key\n"
            "from jax._src import xla_bridge\n"
            "print(sorted(xla_bridge._backends))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_every_local_worker_gets_its_share_of_a_gpus_memory(tmp_path, monkeypatch):
    """Vmapped or not, N workers on one GPU may each take 0.9 / N of its memory (JAX's default, 75 %
    each, would fail the second); the variable is harmless on a CPU."""
    from motorsynergy.experiments.executors import local

    seen = []

    class Finished:
        returncode = 0

        def __init__(self, argv, **kwargs):
            seen.append(kwargs["env"])

        def poll(self):
            return 0

        def wait(self, timeout=None):
            return 0

    import types

    monkeypatch.setattr(local, "subprocess", types.SimpleNamespace(Popen=Finished, STDOUT=subprocess.STDOUT,
                                                                  TimeoutExpired=subprocess.TimeoutExpired))
    plan = load_plan(_plan(tmp_path, GOOD.replace("epochs = 2", "epochs = 2\nseeds = [1, 2]")))
    jobs = plan.jobs("tiny", tmp_path)
    view = Overview("mine", jobs, 2, io.StringIO(), every=1e9, tty=False)
    results = local.run_local(plan, jobs, tmp_path, tmp_path / "mine-tiny", 2, view, poll=0.0, reuse=False)
    assert len(results) == 2 and len(seen) == 2
    assert all(env["XLA_PYTHON_CLIENT_MEM_FRACTION"] == "0.45" for env in seen)


def test_the_coordinator_wakes_when_a_job_ends_not_at_the_next_poll():
    """run_local's wait returns as soon as a worker exits (its core would otherwise idle until the poll ends),
    and waits the whole poll while every worker runs."""
    from motorsynergy.experiments.executors.local import _wait_for_an_exit

    quick = subprocess.Popen([sys.executable, "-c", "pass"])
    slow = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        start = time.monotonic()
        _wait_for_an_exit([slow, quick], poll=30.0)
        assert quick.poll() == 0 and time.monotonic() - start < 20.0
        start = time.monotonic()
        _wait_for_an_exit([slow], poll=0.3)
        assert time.monotonic() - start >= 0.3 and slow.poll() is None
    finally:
        slow.kill()
        slow.wait()


def test_overview_counts_and_estimates(tmp_path):
    import io

    jobs = load_plan("paper3").jobs("quick", tmp_path)[:4]
    stream = io.StringIO()
    view = Overview("paper3", jobs, 2, stream, every=0.0, tty=False)
    for job in jobs[:2]:
        view.job_started(job)
    view.finished[jobs[0].label] = JobResult(jobs[0], 0, 400.0, tmp_path / "x.log")  # 40 000 steps in 400 s
    view.update({jobs[1].label: {"stage": "train", "done": 10, "total": 40, "eta": 300.0}})
    # left: workers free at 300 s (the running job) and now; the 2 queued jobs (40 000 steps x 0.01 s/step
    # each) go to the first free: one ends at 400 s, the other at 300 + 400
    assert view.eta() == pytest.approx(300 + 400)
    assert "1/4 done, 1 running, 2 queued, 0 failed" in view.header()
    assert stream.getvalue().count("\n") <= 4  # a line per event, not per epoch


def test_overview_starts_from_plans_estimate_and_calibrates_it(tmp_path):
    """Before any job ends the time left comes from plan's estimates, the jobs given longest first to the
    first free worker; then they are scaled by the finished jobs' measured / estimated seconds."""
    jobs = load_plan("paper3").jobs("quick", tmp_path)[:4]
    estimates = {jobs[0].label: 100.0, jobs[1].label: 200.0, jobs[2].label: 300.0, jobs[3].label: 400.0}
    view = Overview("paper3", jobs, 2, io.StringIO(), every=0.0, tty=False, estimates=estimates)
    assert view.eta() == pytest.approx(500)  # nothing started: 400 + 100 on one worker, 300 + 200 on the other
    view.job_started(jobs[0])
    view.job_started(jobs[1])
    view.started[jobs[1].label] -= 50  # 50 s into its 200, between stages (no own estimate)
    # workers free at 100 s and 150 s: the 400 s job starts at 100 (ends 500), the 300 s one at 150 (450)
    assert view.eta() == pytest.approx(500, abs=1.0)
    view.job_finished(JobResult(jobs[0], 0, 200.0, tmp_path / "x.log"))  # took twice its estimate
    assert view.calibration() == pytest.approx(2.0)
    view.update({jobs[1].label: {"stage": "train", "eta": 120.0}})
    assert view.eta() == pytest.approx(max(2 * 400, 120 + 2 * 300))  # free at 0 and 120: 800 and 720
    # a job without an estimate falls back to steps x the measured seconds per step
    partial = Overview("paper3", jobs, 1, io.StringIO(), every=0.0, tty=False, estimates={jobs[0].label: 10.0})
    assert partial.eta() is None  # nothing measured yet for the other three


def test_overview_time_left_is_when_the_last_running_job_ends_not_the_mean(tmp_path):
    """Two jobs on two workers, nothing queued, 2 s and 20 s left: 20 s are left (the sum over the workers
    said 11 s; on Paper 1's quick plan it said "9.4 s left" with 22 s to go)."""
    jobs = load_plan("paper3").jobs("quick", tmp_path)[:2]
    view = Overview("paper3", jobs, 2, io.StringIO(), every=0.0, tty=False,
                    estimates={j.label: 100.0 for j in jobs})
    for job in jobs:
        view.job_started(job)
    view.update({jobs[0].label: {"stage": "collect", "eta": 2.0},
                 jobs[1].label: {"stage": "collect", "eta": 20.0}})
    assert view.eta() == pytest.approx(20.0)


def test_overview_adds_a_training_jobs_collection_to_its_own_time_left(tmp_path):
    """In training a job's own time left is its training stage's; its collection comes after (plan's
    estimate of it, scaled as the others by the finished jobs' measured / estimated seconds)."""
    jobs = load_plan("paper3").jobs("quick", tmp_path)[:2]
    view = Overview("paper3", jobs, 1, io.StringIO(), every=0.0, tty=False,
                    estimates={jobs[0].label: 100.0, jobs[1].label: 100.0}, after_training={jobs[1].label: 10.0})
    view.job_started(jobs[0])
    view.job_finished(JobResult(jobs[0], 0, 200.0, tmp_path / "x.log"))  # twice its estimate
    view.job_started(jobs[1])
    view.update({jobs[1].label: {"stage": "train", "eta": 30.0}})
    assert view.eta() == pytest.approx(30.0 + 2 * 10.0)
    view.update({jobs[1].label: {"stage": "collect", "eta": 5.0}})  # collecting: its own time left is all
    assert view.eta() == pytest.approx(5.0)


def test_overview_never_says_nothing_is_left_while_jobs_run(tmp_path):
    jobs = load_plan("paper3").jobs("quick", tmp_path)[:4]
    view = Overview("paper3", jobs, 2, io.StringIO(), every=0.0, tty=False)
    view.job_started(jobs[0])
    view.finished[jobs[0].label] = JobResult(jobs[0], 0, 400.0, tmp_path / "x.log")  # 0.01 s per step
    view.job_started(jobs[1])
    view.started[jobs[1].label] -= 10_000  # it has run longer than the average job, now between stages
    view.update({jobs[1].label: {"stage": "collect", "done": 1, "total": 10, "eta": None}})
    assert view.eta() == pytest.approx(2 * 400 / 2)  # the two queued jobs, over two workers
    for job in jobs[2:]:
        view.job_started(job)
        view.started[job.label] -= 10_000
    assert view.eta() == 1.0 and "about 0 s left" not in view.header()
    for job in jobs:  # all ended: the header says so, with no time left at all
        view.job_finished(JobResult(job, 0, 400.0, tmp_path / "x.log"))
    assert view.header().endswith("4/4 done, 0 running, 0 queued, 0 failed")


def test_workers_end_with_a_killed_reproduce(tmp_path):
    """kill -9 of the coordinator alone: its worker gets SIGTERM from the kernel, checkpoints and stops."""
    plan = _plan(tmp_path, GOOD.replace("epochs = 2", "epochs = 200\nepoch_length = 200\nwarmup_steps = 50\n"
                                        "batch_size = 16\neval_episodes = 0\nalgo_config = { hidden = [8] }"))
    argv = [sys.executable, "-m", "motorsynergy", "reproduce", str(plan), "--scale", "tiny", "--jobs", "1",
            "--results", str(tmp_path / "r")]
    coordinator = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    status = tmp_path / "r" / "mine-tiny" / "jobs" / "a-seed-1.json"
    deadline, pid = time.time() + 300, None
    while time.time() < deadline and pid is None:
        record = json.loads(status.read_text() or "{}") if status.is_file() else {}
        if record.get("stage") == "train" and record.get("done", 0) >= 1:
            pid = int(record["pid"])
        time.sleep(0.3)
    assert pid is not None, "the worker never started training"
    coordinator.kill()
    coordinator.wait()
    deadline = time.time() + 120
    while time.time() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.5)
    else:
        os.kill(pid, signal.SIGKILL)
        pytest.fail("the worker outlived its reproduce")
    log = (tmp_path / "r" / "mine-tiny" / "jobs" / "a-seed-1.log").read_text()
    assert "SIGTERM: finishing this epoch" in log


# ------------------------------------------------------------------------------------------ end to end
def _digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and "jobs" not in p.parts
            and p.suffix not in (".lock",) and p.name != ".motorsynergy.lock"}


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """paper1 at the smoke scale, killed (SIGKILL) once its first job is done, then run again to the end."""
    results = tmp_path_factory.mktemp("reproduce")
    argv = [sys.executable, "-m", "motorsynergy", "reproduce", "paper1", "--scale", "smoke", "--jobs", "1",
            "--results", str(results)]
    first = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    experiment = results / "paper1-smoke"
    status = experiment / "jobs" / "hc-seed-1.json"
    deadline = time.time() + 600
    while time.time() < deadline and first.poll() is None:
        if status.is_file() and json.loads(status.read_text() or "{}").get("state") == "done":
            break
        time.sleep(0.5)
    assert first.poll() is None, first.stdout.read().decode()
    os.killpg(first.pid, signal.SIGKILL)  # the coordinator and its running job, at once
    first.wait()
    done_run = experiment / "HalfCheetah-Energy0-v0" / "sac" / "seed-1"
    before = _digest(done_run)
    second = subprocess.run([*argv[:-4], "--jobs", "2", "--results", str(results)], capture_output=True,
                            text=True, timeout=900)
    return {"experiment": experiment, "done_run": done_run, "before": before, "second": second}


def test_smoke_plan_runs_end_to_end(smoke):
    second, experiment = smoke["second"], smoke["experiment"]
    assert second.returncode == 0, second.stdout + second.stderr
    for env, algo in (("HalfCheetah-Energy0-v0", "sac"), ("HalfCheetah-Energy0-v0", "td3"),
                      ("HalfCheetahHeavy-Energy0-v0", "sac"), ("FullCheetah-Energy0-v0", "sac")):
        run = experiment / env / algo / "seed-1"
        assert json.loads((run / "run.json").read_text())["status"] == "complete"
        assert (run / "synergy.csv").is_file()
    assert (experiment / "report.html").is_file() and (experiment / "summary.csv").is_file()
    claims = (experiment / "claims.md").read_text()
    assert "| synergy rises with performance (primary) | HC |" in claims
    assert "**too few runs**" in claims  # 2 short epochs: nothing after 15 000 steps, no verdict
    assert "quick" not in claims.lower()  # the smoke claims name their own scale only
    assert (experiment / "groups" / "sac-vs-td3-halfcheetah" / "synergy-bars.png").is_file()


def test_a_killed_reproduce_resumes_without_redoing_finished_runs(smoke):
    assert smoke["second"].returncode == 0
    after = _digest(smoke["done_run"])
    assert after == smoke["before"]  # the run finished before the kill was not touched
    assert "done   HC seed 1 (finished earlier)" in smoke["second"].stdout  # no process started for it


# ------------------------------------------------------------------------------- vmapped seeds (GPU path)
# the plan: plan_helpers.VMAPPED_PLAN


def test_a_gpu_scale_groups_the_seeds_of_a_run_and_falls_back_without_a_gpu(tmp_path, monkeypatch):
    import io

    from motorsynergy.experiments import jobs as jobs_module

    path = _plan(tmp_path, VMAPPED_PLAN)
    seen = []

    class Stop(Exception):
        pass

    def runner(plan, selected, *rest):
        seen.append(list(selected))
        raise Stop  # what would run is all this test needs

    def jobs_of(**options):
        with pytest.raises(Stop):
            reproduce(path, "gpu", results=tmp_path, runner=runner, **options)
        return seen[-1]

    out = io.StringIO()
    monkeypatch.setattr(jobs_module, "accelerator_backend", lambda: "cpu")
    assert [j.label for j in jobs_of(stream=out)] == ["A seed 1", "A seed 2"]  # CPU path: a process per seed
    assert "meant for a GPU" in out.getvalue() and "running the CPU path instead" in out.getvalue()
    monkeypatch.setattr(jobs_module, "accelerator_backend", lambda: "gpu")
    grouped = jobs_of(stream=io.StringIO())
    assert [j.label for j in grouped] == ["A seeds 1,2"] and grouped[0].config.train.seeds == (1, 2)
    assert len(jobs_of(stream=io.StringIO(), vmap_seeds=False)) == 2


def test_vmapped_jobs_vmap_their_seeds_unless_the_scale_says_loop(tmp_path):
    plan = load_plan(_plan(tmp_path, VMAPPED_PLAN))
    assert [j.config.train.seed_batching for j in plan.jobs("gpu", tmp_path, vmap_seeds=True)] == ["vmap"]
    assert [j.config.train.seed_batching for j in plan.jobs("gpu", tmp_path)] == ["auto", "auto"]  # one a seed
    looped_text = VMAPPED_PLAN.replace("vmap_seeds = true", 'vmap_seeds = true\nseed_batching = "loop"')
    looped = load_plan(_plan(tmp_path, looped_text))
    assert [j.config.train.seed_batching for j in looped.jobs("gpu", tmp_path, vmap_seeds=True)] == ["loop"]


def test_a_vmapped_job_trains_every_seed_of_its_run_in_one_process(tmp_path):
    import io

    path = _plan(tmp_path, VMAPPED_PLAN)
    out = io.StringIO()
    result = reproduce(path, "gpu", results=tmp_path, stream=out, vmap_seeds=True)  # forced, here on the CPU
    assert not result.failures, out.getvalue()
    assert [r.job.label for r in result.results] == ["A seeds 1,2"]
    experiment = tmp_path / "vm-gpu"
    status = json.loads((experiment / "jobs" / "a-seeds-1-2.json").read_text())
    assert status["state"] == "done"
    for seed in (1, 2):
        run = experiment / "VA-Energy0-v0" / "sac" / f"seed-{seed}"
        meta = json.loads((run / "run.json").read_text())
        assert meta["status"] == "complete" and meta["seeds_in_process"] == [1, 2]
        assert meta["seeds_vmapped"] is True  # stacked and vmapped here on the CPU too, as the option says
        assert (run / "synergy.csv").is_file()
    assert (experiment / "summary.csv").is_file() and (experiment / "report.html").is_file()
    again = reproduce(path, "gpu", results=tmp_path, stream=io.StringIO(), vmap_seeds=True)
    assert [r.skipped for r in again.results] == [True]  # finished: no process started again


def test_jobs_auto_measures_real_processes_side_by_side(tmp_path):
    """The real measurement: 1 and 2 training processes of a tiny plan started together (no mock)."""
    from motorsynergy.experiments.concurrency import measure_concurrency

    plan = load_plan(_plan(tmp_path, VMAPPED_PLAN))
    job = plan.jobs("gpu", tmp_path)[0]
    entry = measure_concurrency(plan, job, cores=2, steps=100)
    assert set(entry["rates"]) == {"1", "2"} and all(r > 0 for r in entry["rates"].values())
    assert entry["best"] in (1, 2)


def test_a_plan_at_a_scale_is_one_object_with_its_jobs_folder_groups_and_claims(tmp_path):
    plan = load_plan("paper1")
    at = plan.at("decisive", tmp_path)
    assert at.experiment == tmp_path / "paper1-decisive"
    assert [r.name for r in at.runs] == [r.name for r in plan.runs_at("decisive")]
    assert at.claims == plan.claims_at("decisive") and at.groups == plan.groups_at("decisive")
    assert at.run_dirs == [j.run_dir for j in plan.jobs("decisive", tmp_path)]
    assert all(d.is_relative_to(at.experiment) for d in at.run_dirs)
    with pytest.raises(MotorsynergyError, match="no scale"):
        plan.at("huge")


def test_speeds_older_than_their_lifetime_are_measured_again(tmp_path, monkeypatch):
    """A day-old measurement is measured again, a fresh one kept unless --remeasure; plan says how old they are."""
    import time as time_module

    from motorsynergy.experiments import cost

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    now = time_module.time()
    old, fresh = now - cost.MAX_SPEED_AGE_S - 60, now - 60
    assert cost.speed_age({"measured": old}) == pytest.approx(cost.MAX_SPEED_AGE_S + 60, abs=5)
    recalibrated = {"measured": old, "observed": {"for": old, "recorded": fresh, "ratio": 1.2, "workers": 2}}
    assert cost.speed_age(recalibrated) == pytest.approx(60, abs=5)  # a recent run's ratio renews it
    other = {"measured": old, "observed": {"for": old - 1, "recorded": fresh}}
    assert cost.speed_age(other) > cost.MAX_SPEED_AGE_S  # a ratio of another measurement does not
    assert cost.speed_age({"train": 1.0}) is None

    plan = load_plan("paper1")
    jobs = plan.jobs("smoke", "results")
    base = {"train": 200.0, "eval": 2000.0, "rollout": 5000.0, "startup": 5.0, "model": cost.SPEED_MODEL}
    keys = sorted({cost.speed_key(j) for j in jobs})
    cache = {key: {**base, "measured": old if i == 0 else fresh} for i, key in enumerate(keys)}
    (tmp_path / "motorsynergy").mkdir()
    (tmp_path / "motorsynergy" / "speeds.json").write_text(json.dumps(cache))
    measured, reasons = [], []
    monkeypatch.setattr(cost, "measure_speed", lambda job: measured.append(cost.speed_key(job)) or
                        {**base, "train": 400.0, "measured": time_module.time()})
    cost.plan_costs(plan, "smoke", measure=False)
    assert measured == []  # --no-measure uses what is cached, however old
    cost.plan_costs(plan, "smoke", on_measure=lambda job, why: reasons.append(why))
    assert measured == [keys[0]] and reasons == [f"the cached one is {cost.MAX_SPEED_AGE_S / 3600:.0f} h old"]
    assert cost.read_cache()[keys[0]]["train"] == 400.0 and cost.read_cache()[keys[1]]["train"] == 200.0
    measured.clear()
    reasons.clear()
    cost.plan_costs(plan, "smoke", on_measure=lambda job, why: reasons.append(why), remeasure=True)
    assert sorted(measured) == keys and set(reasons) == {"asked for (--remeasure)"}  # fresh ones too
    out = subprocess.run([sys.executable, "-m", "motorsynergy", "plan", "paper1", "--scale", "smoke",
                          "--no-measure"], capture_output=True, text=True, check=True,
                         env={**os.environ, "XDG_CACHE_HOME": str(tmp_path)}).stdout
    assert "speeds from " in out and "--remeasure measures them now" in out  # their age, always said
