"""Experiment plans: a paper's every run, its figures and its claims, at a named scale, in one TOML file.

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
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.config import PipelineConfig

__all__ = ["CLAIM_CHOICES", "CLAIM_TESTS", "SHIPPED_PLANS", "Claim", "Group", "Job", "Plan", "PlanRun",
           "load_plan"]

#: The plans shipped with the package (``motorsynergy/plans/<name>.toml``).
SHIPPED_PLANS = ("paper1", "paper2", "paper3")
#: How a claim is tested against the per-run metrics (docs/reproducing.md, "Claims").
CLAIM_TESTS = ("positive", "negative", "greater", "less")

_TOP_KEYS = {"plan", "defaults", "scales", "runs", "groups", "claims"}
_PLAN_KEYS = {"name", "title", "description"}
_RUN_KEYS = {"name", "env_id", "description"}
_GROUP_KEYS = {"name", "runs", "figures"}
#: A claim's statistical choices (docs/reproducing.md, 'Claims'): fields of :class:`Claim`, whose annotations
#: and defaults are their types and defaults.
CLAIM_CHOICES = ("primary", "from_step", "skip_checkpoints", "final_checkpoints", "min_checkpoints", "pooled",
                  "speed_tolerance", "min_rise", "require_learned")
_CLAIM_KEYS = {"name", "text", "test", "metric", "runs", "scales", *CLAIM_CHOICES}
#: Pipeline settings a plan may set beside the training fields.
_PIPELINE_KEYS = {"collect", "collect_every", "analysis_agent", "analysis"}
#: Training fields a plan does not set: the executor sets them per job.
_JOB_KEYS = {"results", "experiment", "resume", "name", "overrides"}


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
                                    fix=f"use one of {sorted(self.scales)}{_did_you_mean(scale, self.scales)}")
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
        pipeline = {k: settings.pop(k) for k in list(settings) if k in _PIPELINE_KEYS}
        settings.pop("seeds", None)
        train = _train_config(settings, where=f"{self.path}: run {run.name!r} at scale {scale!r}")
        train = dataclasses.replace(train, seeds=tuple(int(s) for s in seeds), results=str(results),
                                    experiment=self.experiment(scale), name=f"{self.name}/{run.name}")
        return PipelineConfig(train=train, **pipeline)

    def seeds(self, run: PlanRun, scale: str) -> tuple[int, ...]:
        return tuple(int(s) for s in self.settings(run, scale).get("seeds", (1,)))

    def jobs(self, scale: str, results: str | Path = "results", *, vmap_seeds: bool = False) -> list[Job]:
        """Every (run, seed) of ``scale``, in plan order; runs with the same folder must be the same run.

        ``vmap_seeds``: one job per run instead, training all its seeds in one process (the run folders
        are the same, one per seed; the learner states are stacked and ``jax.vmap``-ed on a GPU).
        """
        if vmap_seeds:
            single = {(j.run, j.seed): j for j in self.jobs(scale, results)}  # the folder checks, once
            grouped: list[Job] = []
            for run in self.runs_at(scale):
                seeds = tuple(s for s in self.seeds(run, scale) if (run.name, s) in single)
                if seeds:
                    config = self.pipeline_config(run, scale, results, seeds)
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
                                f"{_did_you_mean(unknown[0], names)}",
                                where=where, fix=f"use some of {sorted(names)}")
    algo_values = {k: tuple(v) if isinstance(v, list) else v for k, v in algo_config.items()}
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
    return TrainConfig(**values, algo_config=config_type(**algo_values))


def run_slug(text: str) -> str:
    """A run name as a file name: lower case, letters and digits, runs of others as one ``-``."""
    keep = "".join(c if c.isalnum() else "-" for c in text.lower())
    return "-".join(p for p in keep.split("-") if p)


def _did_you_mean(word: str, choices: Any) -> str:
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _train_fields() -> set[str]:
    from motorsynergy.rl.common.config import TrainConfig

    return {f.name for f in dataclasses.fields(TrainConfig)}


def _line_of(text: str, key: str, after: int = 0) -> int:
    """The 1-based line of the first ``key =`` (or ``[...key...]`` header, else ``"key"``) from line ``after``."""
    pattern = re.compile(rf'^\s*("?){re.escape(key)}\1\s*=|^\s*\[+[^\]]*\b{re.escape(key)}\b')
    quoted = re.compile(rf'"{re.escape(key)}"')  # a value in a list: runs = ["A", "B"]
    lines = text.splitlines()
    for search in (pattern, quoted):
        for i in range(max(after - 1, 0), len(lines)):
            if search.search(lines[i]):
                return i + 1
    return 0


class _Checker:
    """Validation errors that name the file, the line and the key."""

    def __init__(self, path: Path, text: str) -> None:
        self.path, self.text = path, text

    def fail(self, message: str, key: str, *, fix: str, after: int = 0) -> MotorsynergyError:
        line = _line_of(self.text, key, after)
        where = f"{self.path}, line {line}" if line else str(self.path)
        return MotorsynergyError(message, where=where, fix=fix)

    def keys(self, table: Mapping[str, Any], allowed: set[str], what: str, after: int = 0) -> None:
        for key in table:
            if key not in allowed:
                raise self.fail(f"unknown key {key!r} in {what}{_did_you_mean(key, allowed)}", key,
                                fix=f"use some of {sorted(allowed)}", after=after)

    def settings(self, table: Any, what: str, after: int = 0) -> dict[str, Any]:
        if not isinstance(table, Mapping):
            raise self.fail(f"{what} must be a table of run settings", what.split()[-1],
                            fix="e.g. epochs = 50", after=after)
        allowed = (_train_fields() - _JOB_KEYS) | _PIPELINE_KEYS | {"description"}
        self.keys(table, allowed, what, after)
        for key in ("collect", "analysis", "algo_config", "env_kwargs"):
            if key in table and not isinstance(table[key], Mapping):
                raise self.fail(f"{key} in {what} must be a table", key, fix=f"e.g. {key} = {{ ... }}",
                                after=after)
        if "seeds" in table and (not isinstance(table["seeds"], list) or not table["seeds"]):
            raise self.fail(f"seeds in {what} must be a non-empty list", "seeds", fix="e.g. seeds = [1, 2, 3]",
                            after=after)
        return {k: v for k, v in table.items() if k != "description"}

    def names(self, items: Any, what: str) -> list[Mapping[str, Any]]:
        if not isinstance(items, list) or not all(isinstance(i, Mapping) for i in items):
            raise self.fail(f"{what} must be an array of tables ([[{what}]])", what,
                            fix=f"write [[{what}]] blocks")
        seen: set[str] = set()
        for item in items:
            name = item.get("name")
            if not isinstance(name, str) or not name:
                raise self.fail(f"every [[{what}]] needs a name", what, fix='add name = "..."')
            if name in seen:
                raise self.fail(f"two [[{what}]] are called {name!r}", name, fix="give each a unique name")
            seen.add(name)
        return items


def _plan_path(source: str | Path) -> Path:
    text = str(source)
    if text in SHIPPED_PLANS:
        return Path(str(resources.files("motorsynergy") / "plans" / f"{text}.toml"))
    path = Path(text)
    if not path.is_file():
        raise MotorsynergyError(f"no plan file {text!r}", where="plan",
                                fix=f"pass a .toml file or one of {list(SHIPPED_PLANS)}"
                                    f"{_did_you_mean(text, SHIPPED_PLANS)}")
    return path


def load_plan(source: str | Path) -> Plan:
    """Read and validate a plan: a shipped name (``paper1``, ``paper2``, ``paper3``) or a TOML file.

    Every error names the file, the line and the key, and says how to fix it. Env ids, algorithms,
    figure kinds and the settings of every (run, scale) are checked here, so a plan fails before
    anything is trained.
    """
    path = _plan_path(source)
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except UnicodeDecodeError as exc:
        raise MotorsynergyError(f"not a text file (byte {exc.start} is not UTF-8)", where=str(path),
                                fix="pass a TOML plan file (docs/reproducing.md, 'Plan files')") from exc
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise MotorsynergyError(f"cannot read the plan: {exc}", where=str(path),
                                fix="fix the TOML syntax at the line named") from exc
    check = _Checker(path, text)
    check.keys(data, _TOP_KEYS, "the plan file")
    head = data.get("plan")
    if not isinstance(head, Mapping) or not head.get("name"):
        raise check.fail("the plan needs a [plan] table with a name", "plan", fix='add [plan] name = "my-plan"')
    check.keys(head, _PLAN_KEYS, "[plan]")
    from motorsynergy.rundata import check_experiment_name

    check_experiment_name(str(head["name"]), where=f"{path}: [plan] name")
    defaults = check.settings(data.get("defaults", {}), "[defaults]")
    scales_table = data.get("scales")
    if not isinstance(scales_table, Mapping) or not scales_table:
        raise check.fail("the plan needs at least one [scales.NAME] table", "scales",
                         fix="add e.g. [scales.quick] epochs = 50")
    scales, scale_runs, scale_vmap = {}, {}, {}
    for scale, table in scales_table.items():
        check_experiment_name(f"{head['name']}-{scale}", where=f"{path}: [scales.{scale}]")
        if isinstance(table, Mapping) and "vmap_seeds" in table:
            if not isinstance(table["vmap_seeds"], bool):
                raise check.fail(f"vmap_seeds in [scales.{scale}] must be true or false, got "
                                 f"{table['vmap_seeds']!r}", "vmap_seeds", fix="vmap_seeds = true",
                                 after=_line_of(text, scale))
            scale_vmap[scale] = table["vmap_seeds"]
            table = {k: v for k, v in table.items() if k != "vmap_seeds"}
        if isinstance(table, Mapping) and "runs" in table:
            kept = table["runs"]
            if not isinstance(kept, list) or not kept or not all(isinstance(r, str) for r in kept):
                raise check.fail(f"runs in [scales.{scale}] must be a non-empty list of run names", "runs",
                                 fix='e.g. runs = ["HC"]', after=_line_of(text, scale))
            scale_runs[scale] = tuple(kept)
            table = {k: v for k, v in table.items() if k != "runs"}
        scales[scale] = check.settings(table, f"[scales.{scale}]", after=_line_of(text, scale))
    runs = []
    for item in check.names(data.get("runs"), "runs"):
        after = _line_of(text, str(item["name"]))
        own = {k: v for k, v in item.items() if k not in _RUN_KEYS and k not in scales}
        per_scale = {s: check.settings(item[s], f"[runs.{s}] of run {item['name']!r}", after)
                     for s in scales if s in item}
        if "env_id" not in item:
            raise check.fail(f"run {item['name']!r} has no env_id", str(item["name"]),
                             fix='add env_id = "HalfCheetah-Energy0-v0" (motorsynergy envs lists them)')
        runs.append(PlanRun(str(item["name"]), str(item["env_id"]),
                            check.settings(own, f"run {item['name']!r}", after), per_scale,
                            str(item.get("description", ""))))
    run_names = [r.name for r in runs]
    slugs: dict[str, str] = {}
    for name in run_names:  # job logs and status files are named by the slug: two runs must not share one
        slug = run_slug(name)
        if slug in slugs:
            raise check.fail(f"runs {slugs[slug]!r} and {name!r} would share the job files jobs/{slug}-seed-K.log",
                             name, fix="rename one so that the names differ in letters or digits")
        slugs[slug] = name
    for scale, kept in scale_runs.items():
        for member in kept:
            if member not in run_names:
                raise check.fail(f"[scales.{scale}] keeps an unknown run {member!r}"
                                 f"{_did_you_mean(member, run_names)}", member, fix=f"use some of {run_names}")
    groups = []
    from motorsynergy.plots.kinds import KINDS

    kinds = [k.name for k in KINDS if k.takes == "groups"]
    for item in check.names(data.get("groups", []), "groups"):
        check.keys(item, _GROUP_KEYS, f"group {item['name']!r}")
        members = tuple(str(r) for r in item.get("runs", ()))
        for member in members:
            if member not in run_names:
                raise check.fail(f"group {item['name']!r} names an unknown run {member!r}"
                                 f"{_did_you_mean(member, run_names)}", member, fix=f"use some of {run_names}")
        figures = tuple(str(f) for f in item.get("figures", ()))
        for figure in figures:
            if figure not in kinds:
                raise check.fail(f"group {item['name']!r}: unknown figure kind {figure!r}"
                                 f"{_did_you_mean(figure, kinds)}", figure, fix=f"use some of {kinds}")
        groups.append(Group(str(item["name"]), members, figures))
    claims = []
    for item in check.names(data.get("claims", []), "claims"):
        check.keys(item, _CLAIM_KEYS, f"claim {item['name']!r}")
        test = str(item.get("test", ""))
        if test not in CLAIM_TESTS:
            raise check.fail(f"claim {item['name']!r}: unknown test {test!r}", "test",
                             fix=f"use one of {list(CLAIM_TESTS)}", after=_line_of(text, str(item["name"])))
        members = tuple(str(r) for r in item.get("runs", ()))
        for member in members:
            if member not in run_names:
                raise check.fail(f"claim {item['name']!r} names an unknown run {member!r}"
                                 f"{_did_you_mean(member, run_names)}", member, fix=f"use some of {run_names}")
        if test in ("greater", "less") and len(members) != 2:
            raise check.fail(f"claim {item['name']!r}: test {test!r} compares exactly two runs", "runs",
                             fix='runs = ["A", "B"] (A greater/less than B)',
                             after=_line_of(text, str(item["name"])))
        choices = _claim_choices(check, item, text)
        claim_scales = item.get("scales", [])
        if not isinstance(claim_scales, list) or any(sc not in scales for sc in claim_scales):
            raise check.fail(f"claim {item['name']!r}: scales must be a list of the plan's scales", "scales",
                             fix=f"use some of {sorted(scales)}", after=_line_of(text, str(item["name"])))
        claims.append(Claim(str(item["name"]), str(item.get("text", "")), test, str(item.get("metric", "")),
                            members, scales=tuple(claim_scales), **choices))
        _check_claim_metric(check, claims[-1], text)
    plan = Plan(str(head["name"]), str(head.get("title", head["name"])), str(head.get("description", "")), path,
                defaults, scales, {s: str(t.get("description", "")) for s, t in scales_table.items()},
                tuple(runs), tuple(groups), tuple(claims), scale_runs, scale_vmap)
    for scale in plan.scales:
        primary = [c.name for c in plan.claims_at(scale) if c.primary]
        if len(primary) > 1:
            raise check.fail(f"scale {scale!r} has {len(primary)} primary claims {primary}", "primary",
                             fix="mark one claim primary = true per scale (the others are Holm-corrected)")
    _check_runs(plan)
    return plan


def _claim_choices(check: _Checker, item: Mapping[str, Any], text: str) -> dict[str, Any]:
    """A claim's statistical choices, checked against the types of :class:`Claim` (a bool is not a number)."""
    import typing

    from motorsynergy.rl.common.config import type_description, value_has_type

    hints = typing.get_type_hints(Claim)
    defaults = {f.name: f.default for f in dataclasses.fields(Claim)}
    out: dict[str, Any] = {}
    after = _line_of(text, str(item["name"]))
    for key in CLAIM_CHOICES:
        value, default = item.get(key, defaults[key]), defaults[key]
        example = f"e.g. {key} = {default if default is not None else 500}"
        if not value_has_type(value, hints[key]):
            wanted = type_description(hints[key])
            raise check.fail(f"claim {item['name']!r}: {key} must be {wanted}, got {value!r}", key, fix=example,
                             after=after)
        if isinstance(value, int | float) and not isinstance(value, bool) and value < 0:
            raise check.fail(f"claim {item['name']!r}: {key} must be >= 0, got {value!r}", key, fix=example,
                             after=after)
        out[key] = value
    for key in ("final_checkpoints", "min_checkpoints"):
        if out[key] < 1:
            raise check.fail(f"claim {item['name']!r}: {key} must be >= 1", key, fix=f"e.g. {key} = 3",
                             after=after)
    return out


def _check_claim_metric(check: _Checker, claim: Claim, text: str) -> None:
    from motorsynergy.experiments.claims import CLAIM_METRICS

    after = _line_of(text, claim.name)
    if claim.metric not in CLAIM_METRICS:
        raise check.fail(f"claim {claim.name!r}: unknown metric {claim.metric!r}"
                         f"{_did_you_mean(claim.metric, CLAIM_METRICS)}", "metric",
                         fix=f"use one of {list(CLAIM_METRICS)}", after=after)
    if claim.primary and claim.test in ("positive", "negative") and len(claim.runs) > 1 and not claim.pooled:
        raise check.fail(f"claim {claim.name!r}: a primary claim is one test: name one run, or set pooled = true",
                         "primary", fix='runs = ["HC"]', after=after)


def _check_runs(plan: Plan) -> None:
    """Every env id and algorithm exists, and every (run, scale) gives a valid config."""
    import gymnasium

    import motorsynergy.tasks  # noqa: F401  (registers the motorsynergy ids)

    known = {name.removeprefix("motorsynergy/") for name in gymnasium.envs.registry}
    for run in plan.runs:
        if run.env_id not in known:
            raise MotorsynergyError(f"run {run.name!r}: unknown env id {run.env_id!r}"
                                    f"{_did_you_mean(run.env_id, known)}", where=str(plan.path),
                                    fix="motorsynergy envs lists the ids")
        for scale in plan.scales:
            try:
                plan.pipeline_config(run, scale, "results", plan.seeds(run, scale))
            except MotorsynergyError as exc:
                raise MotorsynergyError(f"run {run.name!r} at scale {scale!r}: {exc.what}",
                                        where=str(plan.path), fix=exc.fix) from exc
            except TypeError as exc:
                raise MotorsynergyError(f"run {run.name!r} at scale {scale!r}: {exc}", where=str(plan.path),
                                        fix="check the settings' names and types") from exc
