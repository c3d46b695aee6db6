"""The Ray executor (``reproduce --executor ray``): a plan's jobs as Ray tasks, lost workers retried.

Three parts: (1) without Ray, a fake of the Ray API with Ray's retry rule (a task whose worker
process dies is run again while ``max_retries`` allows; a task that returns is never re-run) drives
the real driver loop and the real task body, whose worker processes are killed mid-job: the retry
runs the same job again (attempt 2 in the log), the killed attempt's worker leaves no orphan, a job
that fails by itself is not retried, and exhausted retries are a failure with a clear message;
(2) a missing Ray is a clear error; (3) with Ray installed, a tiny plan runs end to end on a local
Ray with two CPUs and leaves run folders that the local executor finds complete.
"""

from __future__ import annotations

import io
import json
import signal
import subprocess
import sys
import threading
import time
import types
from pathlib import Path

import pytest

pytest.importorskip("motorsynergy.rl", reason="the rl layer is not installed")

from motorsynergy import MotorsynergyError
from motorsynergy.experiments.executors import ray as ray_executor
from motorsynergy.experiments.plan_file import load_plan
from motorsynergy.experiments.reproduce import Overview, job_files, read_status, run_local

RUN_TOML = """
[[runs]]
name = "{name}"
env_id = "{env_id}"
algo = "{algo}"
"""


def write_plan(folder: Path, runs: list[tuple[str, str, str]]) -> Path:
    """A tiny plan (one seed, 2 epochs of 200 steps, 8x8 networks, 10 x 250 rollout steps)."""
    text = """
[plan]
name = "tiny"
title = "tiny plan of the Ray executor's tests"

[defaults]
epoch_length = 200

[scales.smoke]
seeds = [1]
epochs = 2
checkpoint_every = 1
warmup_steps = 100
batch_size = 32
buffer_size = 1000
eval_episodes = 1
algo_config = { hidden = [8, 8] }
collect = { n_episodes = 10, n_steps = 250 }
analysis = { window = "fixed", start = 0, length = 40 }
""" + "".join(RUN_TOML.format(name=n, env_id=e, algo=a) for n, e, a in runs)
    path = folder / "tiny.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie waiting for its reaper counts as dead)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


# --------------------------------------------------------------------------------------------- fake Ray
#: The fake's "Ray worker process": runs the real task body on one spec and prints its result.
#: Ctrl-C raises KeyboardInterrupt even where the parent ignores SIGINT (an ignored signal is inherited:
#: pytest-xdist workers and shell background jobs ignore it, and Python then installs no handler of its own).
RAY_WORKER = ("import json, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
              "from motorsynergy.experiments.executors.ray import run_task; "
              "print(json.dumps(run_task(json.loads(sys.argv[1]))))")
#: Stands in for the training worker: keeps its status file current like the real one, then ends.
FAKE_WORKER = """
import json, os, sys, time
status, run = sys.argv[1], sys.argv[2]
def write(**fields):
    tmp = status + ".tmp"
    with open(tmp, "w") as f:
        json.dump({"label": run + " seed 1", "pid": os.getpid(), **fields}, f)
    os.replace(tmp, status)
if run == "B":
    print("error: B failed by itself", flush=True)
    sys.exit(1)
if run == "D":
    os.kill(os.getpid(), 9)  # as the kernel's out-of-memory killer would
write(state="running", stage="train", done=1, total=2, eta=1.0)
time.sleep(2.0)
write(state="done", stage="train", done=2, total=2, eta=0.0)
print("fake worker done", flush=True)
"""


class _Ref:
    def __init__(self, label: str) -> None:
        self.label = label
        self.done = threading.Event()
        self.value: dict | None = None
        self.error: BaseException | None = None


class FakeRay:
    """The part of Ray's API run_ray uses, with Ray's rule for retries on system failures.

    ``lose``: label -> the attempts whose worker process is SIGKILLed once the job is running
    (a lost worker: its node died). Each task runs :func:`run_task` in a process of its own, as a
    Ray worker would.
    """

    class exceptions:  # the shape of ray.exceptions
        class RayError(Exception):
            pass

        class WorkerCrashedError(RayError):
            pass

    def __init__(self, lose: dict[str, set[int]] | None = None, interrupt: bool = False) -> None:
        self.lose = lose or {}
        self.interrupt = interrupt
        self.initialized = False
        self.inits: list[dict] = []
        self.shutdowns = 0
        self.options: dict = {}
        self.function = None
        self.attempts: dict[str, int] = {}
        self.orphans: list[int] = []
        self.cancels: list[tuple[str, bool]] = []
        self.waits = 0

    def cluster_resources(self) -> dict:
        return {"CPU": 5.0}

    def is_initialized(self) -> bool:
        return self.initialized

    def init(self, **kwargs) -> None:
        self.inits.append(kwargs)
        self.initialized = True

    def shutdown(self) -> None:
        self.shutdowns += 1
        self.initialized = False

    def remote(self, **options):
        self.options = options

        def wrap(function):
            self.function = function
            return types.SimpleNamespace(remote=self._submit)

        return wrap

    def _submit(self, spec: dict) -> _Ref:
        ref = _Ref(spec["label"])
        if not self.interrupt:
            threading.Thread(target=self._run, args=(ref, spec), daemon=True).start()
        return ref

    def _run(self, ref: _Ref, spec: dict) -> None:
        try:
            self._attempts(ref, spec)
        except BaseException as exc:  # a broken fake must fail the test, not hang it
            ref.error = exc
            ref.done.set()

    def _attempts(self, ref: _Ref, spec: dict) -> None:
        while True:
            attempt = self.attempts[ref.label] = self.attempts.get(ref.label, 0) + 1
            process = subprocess.Popen([sys.executable, "-c", RAY_WORKER, json.dumps(spec)],
                                       stdout=subprocess.PIPE, text=True)
            if attempt in self.lose.get(ref.label, set()):
                status = Path(spec["status"])
                deadline = time.time() + 600
                while read_status(status).get("stage") != "train" and time.time() < deadline:
                    time.sleep(0.02)
                worker = int(read_status(status)["pid"])
                process.kill()
                process.wait()
                time.sleep(1.0)  # the kernel kills the worker when its parent dies
                if _alive(worker):
                    self.orphans.append(worker)
                if attempt <= self.options["max_retries"]:
                    continue
                ref.error = self.exceptions.WorkerCrashedError("the worker died (node lost)")
            else:
                out, _ = process.communicate(timeout=600)
                ref.value = json.loads(out.strip().splitlines()[-1])
            ref.done.set()
            return

    def wait(self, refs, *, num_returns=1, timeout=None):
        self.waits += 1
        if self.interrupt:
            if self.waits == 1:
                raise KeyboardInterrupt
            return [], list(refs)  # the cancelled tasks did not end within the grace time
        deadline = time.time() + (timeout or 0)
        while sum(r.done.is_set() for r in refs) < num_returns and time.time() < deadline:
            time.sleep(0.02)
        ready = [r for r in refs if r.done.is_set()]
        return ready, [r for r in refs if not r.done.is_set()]

    def get(self, ref: _Ref):
        if ref.error is not None:
            raise ref.error
        return ref.value

    def cancel(self, ref: _Ref, *, force: bool = False) -> None:
        self.cancels.append((ref.label, force))


@pytest.fixture()
def fake_jobs(tmp_path, monkeypatch):
    """Four jobs (A, B, C, D) of a tiny plan whose worker is :data:`FAKE_WORKER`."""
    plan = load_plan(write_plan(tmp_path, [("A", "HalfCheetah-Energy0-v0", "sac"),
                                           ("B", "HalfCheetahHeavy-Energy0-v0", "sac"),
                                           ("C", "HalfCheetah-Energy0-v0", "td3"),
                                           ("D", "FullCheetah-Energy0-v0", "sac")]))
    monkeypatch.setattr(ray_executor, "worker_argv", lambda plan, job, results, status: [
        sys.executable, "-c", FAKE_WORKER, str(status), job.run])
    results = tmp_path / "results"
    jobs = plan.jobs("smoke", results)
    assert [j.run for j in jobs] == ["A", "B", "C", "D"]
    return plan, jobs, results, results / plan.experiment("smoke")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the orphan check reads /proc (Linux)")
def test_a_lost_worker_is_retried_and_a_failed_job_is_not(fake_jobs, monkeypatch):
    plan, jobs, results, experiment = fake_jobs
    fake = FakeRay(lose={"A seed 1": {1}, "C seed 1": {1, 2}})
    monkeypatch.setitem(sys.modules, "ray", fake)
    stream = io.StringIO()
    overview = Overview("tiny", jobs, 4, stream, tty=False)
    out = ray_executor.run_ray(plan, jobs, results, experiment, 4, overview, poll=0.1, retries=1)

    assert fake.inits == [{"num_cpus": 4, "include_dashboard": False, "log_to_driver": False}]
    assert fake.shutdowns == 1  # we started it, so we shut it down
    assert fake.function is ray_executor.run_task
    assert fake.options == {"num_cpus": 1, "max_retries": 1, "retry_exceptions": False}
    assert overview.n_workers == 5  # the cluster's CPUs, for the overall ETA
    assert fake.orphans == []  # every killed attempt's worker died with it
    by_run = {r.job.run: r for r in out}
    assert sorted(by_run) == ["A", "B", "C", "D"]
    assert fake.attempts == {"A seed 1": 2, "B seed 1": 1, "C seed 1": 2, "D seed 1": 1}

    a, b, c, d = by_run["A"], by_run["B"], by_run["C"], by_run["D"]
    assert a.ok and a.log == job_files(experiment, a.job)[0]
    log_a = a.log.read_text(encoding="utf-8")
    assert "--- attempt 1 on " in log_a and "--- attempt 2 on " in log_a and "fake worker done" in log_a
    assert read_status(job_files(experiment, a.job)[1])["state"] == "done"
    assert not b.ok and b.returncode == 1 and b.error == "B failed by itself"
    assert "--- attempt 2" not in b.log.read_text(encoding="utf-8")
    assert not c.ok and "worker was lost" in c.error and "WorkerCrashedError" in c.error
    assert d.returncode == -9 and d.error == "the worker was killed by signal SIGKILL"  # the task itself ended
    text = stream.getvalue()
    assert "start  A seed 1" in text and "done   A seed 1" in text and "FAILED C seed 1" in text


def test_ctrl_c_cancels_the_tasks_and_disconnects(fake_jobs, monkeypatch):
    plan, jobs, results, experiment = fake_jobs
    fake = FakeRay(interrupt=True)
    monkeypatch.setitem(sys.modules, "ray", fake)
    overview = Overview("tiny", jobs, 2, None)
    with pytest.raises(KeyboardInterrupt):
        ray_executor.run_ray(plan, jobs, results, experiment, 2, overview, address="auto", poll=0.1)
    assert fake.inits == [{"address": "auto", "log_to_driver": False}]
    assert overview.started == {}  # queued in Ray, never started on a node
    # every task is cancelled (a running one: SIGINT, checkpoint and stop), then forced if still running
    labels = [j.label for j in jobs]
    assert fake.cancels == [(label, False) for label in labels] + [(label, True) for label in labels]
    assert fake.shutdowns == 1


def test_ray_already_running_is_used_and_left_running(fake_jobs, monkeypatch):
    plan, jobs, results, experiment = fake_jobs
    fake = FakeRay()
    fake.initialized = True
    monkeypatch.setitem(sys.modules, "ray", fake)
    out = ray_executor.run_ray(plan, jobs[:1], results, experiment, 1, Overview("tiny", jobs[:1], 1, None),
                               poll=0.1)
    assert [r.ok for r in out] == [True]
    assert fake.inits == [] and fake.shutdowns == 0 and fake.initialized


def test_a_node_that_does_not_see_the_results_folder_says_so(tmp_path):
    spec = {"label": "A seed 1", "argv": [sys.executable, "-c", "pass"], "log": str(tmp_path / "no" / "a.log"),
            "status": str(tmp_path / "no" / "a.json"), "plan_file": None}
    out = ray_executor.run_task(spec)
    assert out["returncode"] == 1 and "every node sees at the same path" in out["error"]
    (tmp_path / "no").mkdir()
    spec["plan_file"] = str(tmp_path / "missing.toml")
    assert "plan file" in ray_executor.run_task(spec)["error"]


def test_a_task_does_not_preallocate_a_shared_gpu(tmp_path):
    """Tasks share a node's GPU without knowing how many run: no 75 % preallocation each."""
    (tmp_path / "jobs").mkdir()
    code = "import os; print('prealloc', os.environ.get('XLA_PYTHON_CLIENT_PREALLOCATE'))"
    spec = {"label": "A seed 1", "argv": ["python", "-c", code], "log": str(tmp_path / "jobs" / "a.log"),
            "status": str(tmp_path / "jobs" / "a.json"), "plan_file": None}
    assert ray_executor.run_task(spec)["returncode"] == 0
    assert "prealloc false" in (tmp_path / "jobs" / "a.log").read_text()


def test_task_specs_are_portable(tmp_path, monkeypatch):
    """Absolute paths (a node has another working folder); a shipped plan goes by name."""
    write_plan(tmp_path, [("A", "HalfCheetah-Energy0-v0", "sac")])
    monkeypatch.chdir(tmp_path)
    plan = load_plan("tiny.toml")
    job = plan.jobs("smoke", "results")[0]
    spec = ray_executor.task_spec(plan, job, "results", Path("results") / "tiny-smoke")
    assert spec["plan_file"] == str(tmp_path / "tiny.toml")
    assert spec["log"] == str(tmp_path / "results" / "tiny-smoke" / "jobs" / "a-seed-1.log")
    argv = spec["argv"]
    assert argv[argv.index("--plan") + 1] == spec["plan_file"]
    assert argv[argv.index("--results") + 1] == str(tmp_path / "results")
    assert argv[argv.index("--status") + 1] == spec["status"]
    shipped = load_plan("paper1")
    spec = ray_executor.task_spec(shipped, shipped.jobs("smoke", "results")[0], "results", Path("results"))
    assert spec["plan_file"] is None and spec["argv"][spec["argv"].index("--plan") + 1] == "paper1"


#: A worker that checkpoints and stops on SIGINT, as the trainer does.
INTERRUPTIBLE_WORKER = """
import os, signal, sys, time
signal.signal(signal.SIGINT, signal.default_int_handler)
print("worker", os.getpid(), "started", flush=True)
try:
    time.sleep(60)
except KeyboardInterrupt:
    print("worker interrupted: checkpoint written", flush=True)
    sys.exit(130)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)")
def test_a_cancelled_task_interrupts_its_worker(tmp_path):
    """ray.cancel raises KeyboardInterrupt in the task: its worker gets SIGINT, checkpoints and stops."""
    (tmp_path / "jobs").mkdir()
    log = tmp_path / "jobs" / "a.log"
    spec = {"label": "A seed 1", "argv": [sys.executable, "-c", INTERRUPTIBLE_WORKER], "log": str(log),
            "status": str(tmp_path / "jobs" / "a.json"), "plan_file": None}
    task = subprocess.Popen([sys.executable, "-c", RAY_WORKER, json.dumps(spec)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while "started" not in (log.read_text(encoding="utf-8") if log.exists() else "") and time.time() < deadline:
        time.sleep(0.05)
    worker = int(log.read_text(encoding="utf-8").split("worker ")[1].split()[0])
    task.send_signal(signal.SIGINT)
    _, err = task.communicate(timeout=60)
    assert "KeyboardInterrupt" in err  # the task ends as cancelled
    assert "worker interrupted: checkpoint written" in log.read_text(encoding="utf-8")
    assert not _alive(worker)


def test_missing_ray_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(MotorsynergyError, match=r"motorsynergy\[ray\]"):
        ray_executor.import_ray()
    with pytest.raises(MotorsynergyError, match="needs Ray"):
        ray_executor.run_ray(None, [], "results", Path("results"), 1, None)  # type: ignore[arg-type]


def test_a_ray_that_cannot_start_is_a_clear_error(monkeypatch):
    fake = FakeRay()

    def init(**kwargs):
        raise Exception("The current node timed out during startup.\nmore lines")  # what Ray raises

    fake.init = init
    monkeypatch.setitem(sys.modules, "ray", fake)
    with pytest.raises(MotorsynergyError, match="cannot start or reach Ray: Exception: The current node"):
        ray_executor.run_ray(None, [], "results", Path("results"), 1, None, address="10.0.0.1:6379")  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------- real Ray
def _files(root: Path) -> dict[str, int]:
    """Every file of the run folders below ``root`` with its modification time (ns)."""
    return {p.relative_to(root).as_posix(): p.stat().st_mtime_ns for p in sorted(root.rglob("*"))
            if p.is_file() and "jobs" not in p.relative_to(root).parts and p.name != ".motorsynergy.lock"}


# run_local's Popen forks the test process, where load_plan imported JAX; the child execs at once
@pytest.mark.filterwarnings("ignore:os.fork\\(\\) was called:RuntimeWarning")
def test_a_tiny_plan_runs_end_to_end_on_a_local_ray(tmp_path):
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'motorsynergy[ray]')")
    assert not ray.is_initialized()
    plan = load_plan(write_plan(tmp_path, [("HC", "HalfCheetah-Energy0-v0", "sac"),
                                           ("HC-TD3", "HalfCheetah-Energy0-v0", "td3")]))
    results = tmp_path / "results"
    jobs = plan.jobs("smoke", results)
    experiment = results / plan.experiment("smoke")
    stream = io.StringIO()
    out = ray_executor.run_ray(plan, jobs, results, experiment, 2, Overview("tiny", jobs, 2, stream, tty=False))
    assert not ray.is_initialized()  # the local Ray it started is shut down
    assert sorted((r.job.run, r.ok) for r in out) == [("HC", True), ("HC-TD3", True)], [r.error for r in out]
    for job in jobs:
        run = job.run_dir
        assert run == experiment / "HalfCheetah-Energy0-v0" / job.config.train.algo / "seed-1"
        assert json.loads((run / "run.json").read_text(encoding="utf-8"))["status"] == "complete"
        assert len((run / "progress.csv").read_text(encoding="utf-8").splitlines()) == 1 + 2
        assert sorted(p.name for p in (run / "rollouts").glob("*.npz")) == ["000001.npz", "000002.npz"]
        assert len((run / "synergy.csv").read_text(encoding="utf-8").splitlines()) == 1 + 2
        log, status = job_files(experiment, job)
        assert "--- attempt 1 on " in log.read_text(encoding="utf-8")
        assert read_status(status)["state"] == "done"
    # the local executor finds every run complete and current: it rewrites nothing
    before = _files(experiment)
    again = run_local(plan, jobs, results, experiment, 2, Overview("tiny", jobs, 2, None))
    assert all(r.ok for r in again), [r.error for r in again]
    assert _files(experiment) == before
