"""The whole job in one call: train → collect → analyze → summarize → report, resumable at every step.

Each stage skips what is complete and current and redoes what is missing or stale:

* **train** — a seed whose run is ``complete`` with the requested config is skipped; a
  run that stopped early (or has fewer epochs than asked) is resumed from its last
  complete checkpoint; a run trained with a *different* config is an error (retraining
  would destroy it), with the differences named.
* **collect** — :func:`motorsynergy.experiments.collect.collect_run` per run (side by side in child processes
  when asked: :mod:`motorsynergy.experiments.parallel_collect`); when asked, too, child processes collect
  each grid checkpoint while the runs still train (:mod:`motorsynergy.experiments.follow_collect`), and the
  stage skips those.
* **analyze**, **summarize** — :mod:`motorsynergy.experiments.analyze`.
* **report** — ``report.html`` (:mod:`motorsynergy.experiments.report`).

Stopping the pipeline at any point (Ctrl-C, a crash, a killed machine) leaves only
complete files behind (atomic writes); running the same call again continues where
it stopped, bit for bit: training stores the replay buffer of the newest checkpoint
(``save_buffer=True, buffer_retention="latest"``; ``PipelineConfig.exact_resume=False`` turns it
off, and ``train.save_buffer=True`` keeps every checkpoint's buffer instead),
so a resumed run equals an uninterrupted one at the disk cost of one buffer.

Before anything is trained the analysis window is checked against the rollout length
(a pipeline must not train for hours to fail at analysis), and the whole call holds the
experiment's lock (:func:`motorsynergy.fileio.folder_lock`): a second pipeline on the
same experiment fails at once, naming the first.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.analyze import analyze_run_stage, check_window_fits, summarize_stage
from motorsynergy.experiments.collect import CollectReport, run_label
from motorsynergy.experiments.config import STAGES, PipelineConfig
from motorsynergy.experiments.manifest import Manifest, fingerprint
from motorsynergy.experiments.parallel_collect import collect_runs
from motorsynergy.experiments.progress import Progress, format_seconds
from motorsynergy.experiments.report import report_stage
from motorsynergy.experiments.tracking import Tracking
from motorsynergy.fileio import folder_lock
from motorsynergy.rundata import read_run_json, run_dir

__all__ = ["STAGES", "PipelineConfig", "PipelineReport", "check_before_training", "epoch_reporter", "run_pipeline"]

#: TrainConfig fields that say where and how a run is driven, not what it learns.
_NOT_LEARNING = frozenset({"seeds", "results", "experiment", "resume", "epochs", "name", "checkpoint_every",
                           "save_buffer", "buffer_retention", "buffer_device", "overrides"})
#: Exact resume by default: the replay buffer of the newest checkpoint is kept (see the module docstring).
EXACT_RESUME = {"save_buffer": True, "buffer_retention": "latest"}


@dataclass
class PipelineReport:
    """What a :func:`run_pipeline` call did."""

    trained: list[int] = field(default_factory=list)
    """Seeds trained (or resumed) in this call."""
    train_skipped: list[int] = field(default_factory=list)
    collected: dict[str, CollectReport] = field(default_factory=dict)
    analyzed: dict[str, bool] = field(default_factory=dict)
    """run label -> whether synergy.csv was (re)written in this call."""
    summarized: bool = False
    summary: Any = None
    report_html: Path | None = None
    """The experiment's report.html (written after the summary)."""
    seconds: float = 0.0


def _train_config(config: PipelineConfig, seeds: tuple[int, ...], resume: bool) -> Any:
    """The training config of ``seeds``, with the algorithm's default config filled in (for the fingerprint)."""
    from motorsynergy.rl.registry import get_algorithm

    train = config.train
    algo_config = train.algo_config
    if algo_config is None:
        algo_config = get_algorithm(train.algo).config_type()
    elif isinstance(algo_config, Mapping):
        algo_config = get_algorithm(train.algo).config_type(**dict(algo_config))
    exact = EXACT_RESUME if config.exact_resume and not train.save_buffer else {}
    return dataclasses.replace(train, algo_config=algo_config, seeds=tuple(seeds), resume=resume, **exact)


def _learning_part(train_config: Any) -> dict[str, Any]:
    from motorsynergy.rl.common.config import config_to_dict

    return {k: v for k, v in config_to_dict(train_config).items() if k not in _NOT_LEARNING}


def _differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """``key: old -> new`` for each learning key that differs. A key the old record lacks is a field added by
    a later version: it takes the field's default, which keeps the earlier behaviour (``updates_per_call = 1``)."""
    import dataclasses

    from motorsynergy.rl.common.config import TrainConfig, config_to_dict

    defaults = config_to_dict(TrainConfig())
    added = {f.name for f in dataclasses.fields(TrainConfig)} - set(old) - _NOT_LEARNING
    old = {**{k: defaults[k] for k in added if k in defaults}, **old}
    keys = sorted(set(old) | set(new))
    return [f"{k}: {old.get(k)!r} -> {new.get(k)!r}" for k in keys if old.get(k) != new.get(k)]


#: progress.csv columns shown beside the bar: P and E of the evaluation episodes.
_SHOWN = (("eval/ori_return_mean", "P"), ("eval/energy_mean", "E"), ("eval/return_mean", "return"))


def epoch_reporter(progress: Progress, label: str, epochs: int, start_epoch: int) -> Any:
    """A ``progress_fn(env_steps, metrics)`` for ``rl.train``: one tracker item per epoch, with P and E.

    The first epoch after a start or a resume includes compilation and the warm-up; it is left
    out of the rate and the time left.
    """
    tracker = progress.stage("train", label, epochs, f"epochs {start_epoch + 1}..{epochs}", unit="epoch",
                             initial=start_epoch, exclude_first=True)
    last = {"time": time.perf_counter()}

    def progress_fn(env_steps: int, metrics: Mapping[str, Any]) -> None:
        now = time.perf_counter()
        epoch = int(metrics.get("epoch", tracker.done + 1))
        values = {name: float(metrics[key]) for key, name in _SHOWN
                  if isinstance(metrics.get(key), int | float) and math.isfinite(metrics[key])}
        if "P" in values:
            values.pop("return", None)
        seconds = (now - last["time"]) / max(epoch - tracker.done, 1)
        last["time"] = now
        tracker.done_item(f"epoch {epoch}", seconds, values, done=epoch)
        if epoch >= epochs:
            tracker.finish()

    progress_fn.tracker = tracker  # type: ignore[attr-defined]
    return progress_fn


_Around = Callable[[], contextlib.AbstractContextManager[Any]]


def _train_stage(config: PipelineConfig, progress: Progress, report: PipelineReport, tracking: Tracking,
                 during_training: _Around = contextlib.nullcontext) -> None:
    """Train (or resume) the seeds that need it; ``during_training()`` is entered around the training
    itself, after this stage's manifest records are written (collection while training)."""
    from motorsynergy.rl import list_checkpoints, train

    wanted = _learning_part(_train_config(config, config.seeds, resume=False))
    made_from = fingerprint("train", wanted)
    detail = f"{config.epochs} epochs, seeds {list(config.seeds)}"
    tracker = progress.stage("train", f"{config.env_id}/{config.algo}", len(config.seeds), detail)
    groups: dict[int, list[int]] = {}  # last complete epoch -> seeds to train from there
    for seed, run in zip(config.seeds, config.run_dirs(), strict=True):
        if not run.exists():
            groups.setdefault(0, []).append(seed)
            continue
        record = Manifest(run).entry("train", "config")
        if record is not None and record.get("fingerprint") != made_from:
            # compare what is learned only (records of older versions held driving keys too)
            old = {k: v for k, v in dict(record.get("config") or {}).items() if k not in _NOT_LEARNING}
            differences = _differences(old, wanted)
            if differences:
                raise MotorsynergyError(
                    "this run was trained with a different config: " + "; ".join(differences),
                    where=str(run),
                    fix="use another --experiment name (motorsynergy run) or --results folder (reproduce), "
                        "or delete the run folder to retrain it",
                )
        meta = read_run_json(run) if (run / "run.json").is_file() else {}
        epochs_done = max((e for e, _ in list_checkpoints(run)), default=0)
        if meta.get("status") == "complete" and epochs_done >= int(config.epochs):
            report.train_skipped.append(seed)
            tracker.skip(f"seed {seed}: {epochs_done} epochs")
            continue
        if epochs_done:
            tracker.redo(f"seed {seed}: resuming after epoch {epochs_done}")
        groups.setdefault(epochs_done, []).append(seed)
    if not groups:
        tracker.finish("all seeds already trained")
        return

    for seeds in groups.values():  # written before training, so an interrupted run is known as ours
        for seed in seeds:
            manifest = Manifest(run_dir(config.results, config.experiment, config.env_id, config.algo, seed))
            manifest.data.setdefault("train", {})["config"] = {"fingerprint": made_from, "config": wanted}
            manifest.save()
    # seeds that stopped at the same epoch train together (one process, vmapped over seeds)
    with during_training():
        for epochs_done, seeds in sorted(groups.items()):
            started = time.perf_counter()
            label = f"{config.env_id}/{config.algo}/seed-" + ",".join(str(s) for s in seeds)
            progress_fn = tracking.progress_fn(epoch_reporter(progress, label, int(config.epochs), epochs_done))
            # resume=True also starts fresh runs that have no checkpoint yet
            train(_train_config(config, tuple(seeds), resume=True), progress_fn=progress_fn)
            report.trained.extend(seeds)
            for seed in seeds:
                tracker.done_item(f"seed {seed}", (time.perf_counter() - started) / len(seeds))
    tracker.finish()


def check_before_training(config: PipelineConfig) -> None:
    """Refuse, before any training, analysis settings that the rollouts to be collected cannot serve:
    a window longer than a rollout, or more spatiotemporal components than episodes analysed.

    Run by every pipeline before its first step, and by ``reproduce`` and ``plan`` for every job of a
    plan before the first job starts (a bad setting would otherwise surface after hours of training).
    The message names the agent's actual settings.
    """
    agent = config.analysis_agent
    if agent is None:
        from motorsynergy.experiments.analyze import GYMNASIUM_AGENTS
        from motorsynergy.rl.common.envs import env_metadata, make_env

        agent = GYMNASIUM_AGENTS.get(config.env_id)
        if agent is None:
            try:
                env = make_env(config.env_id, dict(config.train.env_kwargs))
            except Exception:  # a bad env id or kwargs is reported, clearly, by training
                return
            agent = env_metadata(env)["analysis_agent"]
            env.close()
    if agent is None:
        return  # no settings known before training; the analyze stage names the missing agent
    from motorsynergy.experiments.analyze import resolve_agent_settings

    settings = resolve_agent_settings(agent, config.analysis)
    check_window_fits(settings, config.collect.n_steps, where="--steps / --analysis")
    episodes = min(int(settings.n_episodes), int(config.collect.n_episodes))
    if int(settings.n_components) > episodes:
        raise MotorsynergyError(
            f"the analysis of agent {settings.agent!r} asks for {settings.n_components} spatiotemporal "
            f"components, but only {episodes} episodes per checkpoint are analysed (collect n_episodes = "
            f"{config.collect.n_episodes}, analysis n_episodes = {settings.n_episodes}): at most {episodes} exist",
            where="--episodes / --analysis",
            fix=f"collect at least {settings.n_components} episodes (--episodes {settings.n_components}), or "
            f"--analysis '{{\"n_components\": {episodes}}}'")


def run_pipeline(config: PipelineConfig, *, progress: Progress | None = None, tracking: Tracking | None = None,
                 lock: bool = True, collect_processes: int = 1,
                 collect_during_training: int = 0) -> PipelineReport:
    """Run the stages of ``config`` (default: all four); a second call redoes nothing that is current.

    ``tracking`` (default: the backends of ``config.log``) also receives every epoch row and, after
    the analysis, each checkpoint's synergy row. Returns a :class:`PipelineReport` naming what was
    done and what was skipped.

    ``lock=False`` leaves the experiment's lock to the caller: ``motorsynergy reproduce`` holds it
    for the whole plan and runs one job per run folder (each stage still locks its run folder).

    ``collect_processes`` > 1 collects that many runs side by side in child processes
    (:mod:`motorsynergy.experiments.parallel_collect`; the ``motorsynergy`` commands pass one per free
    core). ``collect_during_training`` > 0 starts that many child processes that collect each grid
    checkpoint while the runs train (:mod:`motorsynergy.experiments.follow_collect`; the commands pass
    :func:`~motorsynergy.experiments.follow_collect.follow_processes`: the cores the training leaves free).
    The files are the same either way. Only a caller under ``if __name__ == "__main__":`` should ask for
    either.
    """
    progress = progress or Progress()
    if "train" in config.stages and {"collect", "analyze"} & set(config.stages):
        check_before_training(config)  # before anything is written or trained
    own_tracking = tracking is None
    if tracking is None:
        from motorsynergy.rl.common.config import config_to_dict

        tracking = Tracking(config.log, config=config_to_dict(config) if config.log else None)
    try:
        if not lock:
            return _run_stages(config, progress, tracking, collect_processes, collect_during_training)
        with folder_lock(config.experiment_dir, what=f"experiment {config.experiment_dir}"):
            return _run_stages(config, progress, tracking, collect_processes, collect_during_training)
    finally:
        if own_tracking:
            tracking.close()


def _run_stages(config: PipelineConfig, progress: Progress, tracking: Tracking,
                collect_processes: int = 1, collect_during_training: int = 0) -> PipelineReport:
    report = PipelineReport()
    started = time.perf_counter()
    runs = config.run_dirs()
    if "train" in config.stages:
        during_training: _Around = contextlib.nullcontext
        if "collect" in config.stages and collect_during_training > 0:
            from motorsynergy.experiments.follow_collect import collect_while_training

            def during_training() -> contextlib.AbstractContextManager[Any]:
                return collect_while_training(runs, [config.env_id], config.collect, every=config.collect_every,
                                              progress=progress, processes=collect_during_training)
        _train_stage(config, progress, report, tracking, during_training)
    if "collect" in config.stages:
        report.collected.update(collect_runs(runs, config.collect, every=config.collect_every, progress=progress,
                                             processes=collect_processes))
    if "analyze" in config.stages:
        for run in runs:
            _, redone = analyze_run_stage(
                run, agent=config.analysis_agent, overrides=config.analysis, progress=progress
            )
            report.analyzed[run_label(run)] = redone
            tracking.log_synergy(run)
    if "summarize" in config.stages:
        report.summary, report.summarized = summarize_stage(config.experiment_dir, progress=progress)
    if "report" in config.stages:
        report.report_html = report_stage(config.experiment_dir, progress=progress)[0]
    report.seconds = time.perf_counter() - started
    progress.emit_line("pipeline", config.experiment, f"done in {format_seconds(report.seconds)}")
    return report

