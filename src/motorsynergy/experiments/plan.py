"""Experiment plans: a paper's every run, its figures and its claims, at a named scale, in one TOML file.

This module is the model a plan file becomes; :mod:`motorsynergy.experiments.plan_file` reads and checks
the files (``load_plan``).

A plan file (docs/reproducing.md, "Plan files") has these tables::

    [plan]        name, title, description
    [defaults]    run settings shared by every run (the fields of ``motorsynergy run --config``)
    [scales.S]    run settings of scale S (smoke, quick, paper, or any name), plus a description,
                  optionally ``runs = [...]``: the plan runs this scale keeps (default: every run), and
                  ``vmap_seeds = true``: on a GPU, the seeds of each run train in one vmapped process
    [[runs]]      name, env_id, optional settings; [runs.S] settings of that run at scale S only
    [[groups]]    name, runs (run names), figures (figure kinds, ``motorsynergy plot --list``)
    [[claims]]    name, text, test (positive | negative | greater | less), metric, runs, and the
                  statistical choices of :mod:`motorsynergy.experiments.claims`; ``scales = [...]``
                  limits a claim to some scales (default: every scale that keeps its runs)

A run's settings are resolved in the order ``defaults < scales.S < runs[i] < runs[i].S``. Settings are
the training fields (``epochs``, ``batch_size``, ``algo_config = {hidden = [64, 64]}``, ``seeds``, ...)
and the pipeline's ``collect``, ``collect_every``, ``analysis_agent`` and ``analysis``. Each
(run, seed) is one :class:`Job`: one single-seed pipeline (train → collect → analyze) whose run
folder is ``<results>/<plan>-<scale>/<env-id>/<algo>/seed-<k>``, so two jobs never share a folder, and
a run listed in two plans at the same settings is trained once.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.config import PipelineConfig

__all__ = ["CLAIM_CHOICES", "CLAIM_TESTS", "PIPELINE_KEYS", "SHIPPED_PLANS", "Claim", "Group", "Job", "Plan",
           "PlanAtScale", "PlanRun", "did_you_mean", "run_slug"]

#: The plans shipped with the package (``motorsynergy/plans/<name>.toml``).
SHIPPED_PLANS = ("paper1", "paper2", "paper3")
#: How a claim is tested against the per-run metrics (docs/reproducing.md, "Claims").
CLAIM_TESTS = ("positive", "negative", "greater", "less")

#: A claim's statistical choices (docs/reproducing.md, 'Claims'): fields of :class:`Claim`, whose annotations
#: and defaults are their types and defaults.
CLAIM_CHOICES = ("primary", "from_step", "skip_checkpoints", "final_checkpoints", "min_checkpoints", "pooled",
                  "speed_tolerance", "min_rise", "require_learned")
#: Pipeline settings a plan may set beside the training fields.
PIPELINE_KEYS = {"collect", "collect_every", "analysis_agent", "analysis"}


@dataclass(frozen=True)
class PlanRun:
    """One condition of a plan (env × algorithm × settings), trained once per seed."""

    name: str
    env_id: str
    settings: Mapping[str, Any]
    """This run's own settings (above the defaults and the scale)."""
    per_scale: Mapping[str, Mapping[str, Any]]
    """Settings of this run at one scale only (``[runs.quick]``)."""
    description: str = ""


@dataclass(frozen=True)
class Group:
    """Runs drawn together in the plan's figures."""

    name: str
    runs: tuple[str, ...]
    figures: tuple[str, ...]


@dataclass(frozen=True)
class Claim:
    """A finding of the paper that the plan's tables can test (see :mod:`motorsynergy.experiments.claims`)."""

    name: str
    text: str
    test: str
    metric: str
    runs: tuple[str, ...]
    skip_checkpoints: int = 0
    """Leave out each run's first checkpoints (after ``from_step``) before computing the metric (declared)."""
    scales: tuple[str, ...] = ()
    """The scales this claim is tested at (empty: every scale that keeps all of its runs)."""
    primary: bool = False
    """The plan's primary claim, tested at the 5 % level; every other claim is Holm-corrected."""
    from_step: int = 0
    """Leave out the checkpoints before this training env step (declared once, e.g. 15 000)."""
    final_checkpoints: int = 3
    """'Final' values (FSA, FP, FE, ...) are the mean of the last k checkpoints."""
    min_checkpoints: int = 5
    """A per-run correlation over checkpoints needs at least this many, else it is NaN."""
    pooled: bool = False
    """Pool the seeds of all named runs in one test (default: each run, a body, tested on its own)."""
    speed_tolerance: float = 0.10
    """Speed tasks: a run counts only if its final mean speed is within this fraction of the target."""
    min_rise: float | None = None
    """Development claims: a run counts only if P rose this much (default per task family)."""
    require_learned: bool | None = None
    """Whether the 'learned' precondition applies (default: for development metrics, Corr/DSA/ASA)."""


@dataclass(frozen=True)
class Job:
    """One seed of one run at one scale (a single-seed pipeline config and the run folder it writes), or,
    with vmapped seeds, every seed of one run in one process (``seeds``; ``seed`` is the first)."""

    plan: str
    scale: str
    run: str
    seed: int
    config: PipelineConfig
    seeds: tuple[int, ...] = ()
    """All the seeds of a vmapped job (empty for a single-seed job)."""

    @property
    def all_seeds(self) -> tuple[int, ...]:
        return self.seeds or (self.seed,)

    @property
    def vmapped(self) -> bool:
        """Whether this job trains several seeds in one process."""
        return len(self.all_seeds) > 1

    @property
    def run_dir(self) -> Path:
        """The run folder of the (first) seed."""
        return self.config.run_dirs()[0]

    @property
    def run_dirs(self) -> list[Path]:
        return self.config.run_dirs()

    @property
    def label(self) -> str:
        if self.vmapped:
            return f"{self.run} seeds {','.join(map(str, self.all_seeds))}"
        return f"{self.run} seed {self.seed}"

    @property
    def env_steps(self) -> int:
        """Training env steps of this job (epochs × epoch length × seeds; the warm-up is in the first epoch)."""
        return int(self.config.epochs) * int(self.config.train.epoch_length) * len(self.all_seeds)


@dataclass(frozen=True)
class Plan:
    """A loaded, validated plan file."""

    name: str
    title: str
    description: str
    path: Path
    defaults: Mapping[str, Any]
    scales: Mapping[str, Mapping[str, Any]]
    scale_descriptions: Mapping[str, str]
    runs: tuple[PlanRun, ...]
    groups: tuple[Group, ...]
    claims: tuple[Claim, ...]
    scale_runs: Mapping[str, tuple[str, ...]] = dataclasses.field(default_factory=dict)
    """Scale -> the run names it keeps (``runs = [...]`` under ``[scales.S]``); a scale not listed keeps all."""
    scale_vmap: Mapping[str, bool] = dataclasses.field(default_factory=dict)
    """Scale -> whether it asks for the seeds of each run in one vmapped process (``vmap_seeds = true``)."""

    def at(self, scale: str, results: str | Path = "results") -> PlanAtScale:
        """This plan at ``scale`` with its results root: one object with its jobs, folder, groups and claims."""
        return PlanAtScale(self, self.check_scale(scale), Path(results))

    def wants_vmapped_seeds(self, scale: str) -> bool:
        """Whether ``scale`` asks for one vmapped process per run (on a GPU; see ``reproduce``)."""
        return bool(self.scale_vmap.get(self.check_scale(scale), False))

    def runs_at(self, scale: str) -> tuple[PlanRun, ...]:
        """The runs ``scale`` keeps, in plan order."""
        self.check_scale(scale)
        kept = self.scale_runs.get(scale)
        return self.runs if kept is None else tuple(r for r in self.runs if r.name in kept)

    def groups_at(self, scale: str) -> tuple[Group, ...]:
        """The groups whose every run ``scale`` keeps (a group with a missing run would be drawn half)."""
        names = {r.name for r in self.runs_at(scale)}
        return tuple(g for g in self.groups if set(g.runs) <= names)

    def claims_at(self, scale: str) -> tuple[Claim, ...]:
        """The claims tested at ``scale``: those that name it (or name no scale) and whose runs it keeps."""
        names = {r.name for r in self.runs_at(scale)}
        return tuple(c for c in self.claims
                     if (not c.scales or scale in c.scales) and set(c.runs) <= names)

    def experiment(self, scale: str) -> str:
        """The experiment folder name of ``scale``: ``<plan>-<scale>``."""
        return f"{self.name}-{self.check_scale(scale)}"

    def check_scale(self, scale: str) -> str:
        if scale not in self.scales:
            raise MotorsynergyError(f"plan {self.name!r} has no scale {scale!r}", where=str(self.path),
                                    fix=f"use one of {sorted(self.scales)}{did_you_mean(scale, self.scales)}")
        return scale

    def get_run(self, name: str) -> PlanRun:
        for run in self.runs:
            if run.name == name:
                return run
        raise MotorsynergyError(f"plan {self.name!r} has no run {name!r}", where=str(self.path),
                                fix=f"use one of {[r.name for r in self.runs]}")

    def settings(self, run: PlanRun, scale: str) -> dict[str, Any]:
        """The resolved settings of ``run`` at ``scale``: defaults < scale < run < run at scale."""
        self.check_scale(scale)
        merged: dict[str, Any] = {}
        for layer in (self.defaults, self.scales[scale], run.settings, run.per_scale.get(scale, {})):
            for key, value in layer.items():
                if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
                    merged[key] = {**merged[key], **value}  # tables merge key by key (algo_config, collect)
                else:
                    merged[key] = value
        merged["env_id"] = run.env_id
        return merged

    def pipeline_config(self, run: PlanRun, scale: str, results: str | Path,
                        seeds: Sequence[int]) -> PipelineConfig:
        """The pipeline config of ``run`` at ``scale`` for ``seeds`` (its experiment is ``<plan>-<scale>``)."""
        settings = self.settings(run, scale)
        pipeline = {k: settings.pop(k) for k in list(settings) if k in PIPELINE_KEYS}
        settings.pop("seeds", None)
        train = _train_config(settings, where=f"{self.path}: run {run.name!r} at scale {scale!r}")
        train = dataclasses.replace(train, seeds=tuple(int(s) for s in seeds), results=str(results),
                                    experiment=self.experiment(scale), name=f"{self.name}/{run.name}")
        return PipelineConfig(train=train, **pipeline)

    def seeds(self, run: PlanRun, scale: str) -> tuple[int, ...]:
        return tuple(int(s) for s in self.settings(run, scale).get("seeds", (1,)))

    def jobs(self, scale: str, results: str | Path = "results", *, vmap_seeds: bool = False,
             learner_state: str | None = None) -> list[Job]:
        """Every (run, seed) of ``scale``, in plan order; runs with the same folder must be the same run.

        ``learner_state`` (``"leaves"`` or ``"flat"``, ``reproduce --learner-state``) replaces the scale's
        layout of the learner state in every job (``TrainConfig.learner_state``; docs/training.md, "Speed
        notes"): ``None`` keeps what the plan says.

        ``vmap_seeds``: one job per run instead, training all its seeds in one process (the run folders
        are the same, one per seed), their learner states stacked and ``jax.vmap``-ed on every backend
        unless the scale sets ``seed_batching = "loop"``: on a CPU too, where at 64x64 one vmapped call for
        3 seeds trained 0.8-2.0x as fast per core as one seed a process, 8 seeds 1.2-2.5x
        (docs/benchmarks.md, section 15).
        Vmapped seeds equal their single-seed runs up to float rounding (docs/training.md, "Many seeds").
        """
        if learner_state is not None:
            return [_with_learner_state(job, learner_state)
                    for job in self.jobs(scale, results, vmap_seeds=vmap_seeds)]
        if vmap_seeds:
            single = {(j.run, j.seed): j for j in self.jobs(scale, results)}  # the folder checks, once
            grouped: list[Job] = []
            for run in self.runs_at(scale):
                seeds = tuple(s for s in self.seeds(run, scale) if (run.name, s) in single)
                if seeds:
                    config = self.pipeline_config(run, scale, results, seeds)
                    if config.train.seed_batching == "auto":  # "auto" loops on a CPU: vmap, as the option says
                        config = dataclasses.replace(
                            config, train=dataclasses.replace(config.train, seed_batching="vmap"))
                    grouped.append(Job(self.name, scale, run.name, seeds[0], config, seeds if len(seeds) > 1
                                       else ()))
            return grouped
        jobs: list[Job] = []
        by_folder: dict[Path, Job] = {}
        for run in self.runs_at(scale):
            for seed in self.seeds(run, scale):
                config = self.pipeline_config(run, scale, results, (seed,))
                job = Job(self.name, scale, run.name, seed, config)
                twin = by_folder.get(job.run_dir)
                if twin is not None:
                    if _learning_key(twin.config) != _learning_key(config):
                        raise MotorsynergyError(
                            f"runs {twin.run!r} and {run.name!r} would share the folder {job.run_dir} "
                            "with different settings", where=str(self.path),
                            fix="give one of them another env id or algorithm, or the same settings")
                    continue  # the same run listed twice (e.g. a condition shared by two experiments)
                by_folder[job.run_dir] = job
                jobs.append(job)
        return jobs


def _with_learner_state(job: Job, learner_state: str) -> Job:
    """``job`` with its learner state laid out as ``learner_state`` (``reproduce --learner-state``); an
    unknown layout is refused by ``TrainConfig``'s own check of its field."""
    train = dataclasses.replace(job.config.train, learner_state=learner_state)
    return dataclasses.replace(job, config=dataclasses.replace(job.config, train=train))


def _learning_key(config: PipelineConfig) -> str:
    from motorsynergy.rl.common.config import config_to_dict

    train = {k: v for k, v in config_to_dict(config.train).items() if k != "name"}
    return repr((train, config_to_dict(config.collect), config.collect_every, config.analysis_agent,
                 sorted(dict(config.analysis).items())))


def _train_config(settings: Mapping[str, Any], where: str) -> Any:
    from motorsynergy.rl.common.config import TrainConfig
    from motorsynergy.rl.registry import get_algorithm

    values = dict(settings)
    algo = str(values.get("algo", "sac"))
    algo_config = values.pop("algo_config", None) or {}
    config_type = get_algorithm(algo).config_type
    names = {f.name for f in dataclasses.fields(config_type)}
    unknown = sorted(set(algo_config) - names)
    if unknown:
        raise MotorsynergyError(f"unknown algo_config key(s) {unknown} for {algo}"
                                f"{did_you_mean(unknown[0], names)}",
                                where=where, fix=f"use some of {sorted(names)}")
    algo_values = {k: tuple(v) if isinstance(v, list) else v for k, v in algo_config.items()}
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
    return TrainConfig(**values, algo_config=config_type(**algo_values))


def run_slug(text: str) -> str:
    """A run name as a file name: lower case, letters and digits, runs of others as one ``-``."""
    keep = "".join(c if c.isalnum() else "-" for c in text.lower())
    return "-".join(p for p in keep.split("-") if p)


def did_you_mean(word: str, choices: Any) -> str:
    """`` (did you mean 'X'?)`` for the closest of ``choices``, or an empty string."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


@dataclass(frozen=True)
class PlanAtScale:
    """A plan at one scale, with the results root it writes under: what ``reproduce`` runs and finishes."""

    plan: Plan
    scale: str
    results: Path

    @property
    def experiment(self) -> Path:
        """The experiment folder, ``<results>/<plan>-<scale>``."""
        return self.results / self.plan.experiment(self.scale)

    @property
    def runs(self) -> tuple[PlanRun, ...]:
        return self.plan.runs_at(self.scale)

    @property
    def groups(self) -> tuple[Group, ...]:
        return self.plan.groups_at(self.scale)

    @property
    def claims(self) -> tuple[Claim, ...]:
        return self.plan.claims_at(self.scale)

    @property
    def wants_vmapped_seeds(self) -> bool:
        return self.plan.wants_vmapped_seeds(self.scale)

    def jobs(self, *, vmap_seeds: bool = False) -> list[Job]:
        """Every (run, seed) job, or one job per run with ``vmap_seeds`` (:meth:`Plan.jobs`)."""
        return self.plan.jobs(self.scale, self.results, vmap_seeds=vmap_seeds)

    @property
    def run_dirs(self) -> list[Path]:
        """The run folders of the plan's jobs: exactly what its summary, report and claims read."""
        return [job.run_dir for job in self.jobs()]
