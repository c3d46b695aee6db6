"""Reading and checking plan files (docs/reproducing.md, "Plan files"): every error names the file, the line
and the key, and says how to fix it, so that a plan fails before anything is trained.

The model a file becomes (:class:`~motorsynergy.experiments.plan.Plan` and its parts) lives in
:mod:`motorsynergy.experiments.plan`; this module only reads TOML into it.
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.plan import (
    CLAIM_CHOICES,
    CLAIM_TESTS,
    PIPELINE_KEYS,
    SHIPPED_PLANS,
    Claim,
    Group,
    Plan,
    PlanRun,
    did_you_mean,
    run_slug,
)

__all__ = ["load_plan"]

_TOP_KEYS = {"plan", "defaults", "scales", "runs", "groups", "claims"}
_PLAN_KEYS = {"name", "title", "description"}
_RUN_KEYS = {"name", "env_id", "description"}
_GROUP_KEYS = {"name", "runs", "figures"}
_CLAIM_KEYS = {"name", "text", "test", "metric", "runs", "scales", *CLAIM_CHOICES}
#: Training fields a plan does not set: the executor sets them per job.
_JOB_KEYS = {"results", "experiment", "resume", "name", "overrides"}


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
                raise self.fail(f"unknown key {key!r} in {what}{did_you_mean(key, allowed)}", key,
                                fix=f"use some of {sorted(allowed)}", after=after)

    def settings(self, table: Any, what: str, after: int = 0) -> dict[str, Any]:
        if not isinstance(table, Mapping):
            raise self.fail(f"{what} must be a table of run settings", what.split()[-1],
                            fix="e.g. epochs = 50", after=after)
        allowed = (_train_fields() - _JOB_KEYS) | PIPELINE_KEYS | {"description"}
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
                                    f"{did_you_mean(text, SHIPPED_PLANS)}")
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
    scales, scale_runs, scale_vmap = _read_scales(check, data.get("scales"), str(head["name"]))
    runs = _read_runs(check, data.get("runs"), scales)
    run_names = [r.name for r in runs]
    for scale, kept in scale_runs.items():
        for member in kept:
            if member not in run_names:
                raise check.fail(f"[scales.{scale}] keeps an unknown run {member!r}"
                                 f"{did_you_mean(member, run_names)}", member, fix=f"use some of {run_names}")
    groups = _read_groups(check, data.get("groups", []), run_names)
    claims = _read_claims(check, data.get("claims", []), run_names, scales)
    plan = Plan(str(head["name"]), str(head.get("title", head["name"])), str(head.get("description", "")), path,
                defaults, scales, {s: str(t.get("description", "")) for s, t in data["scales"].items()},
                tuple(runs), tuple(groups), tuple(claims), scale_runs, scale_vmap)
    for scale in plan.scales:
        primary = [c.name for c in plan.claims_at(scale) if c.primary]
        if len(primary) > 1:
            raise check.fail(f"scale {scale!r} has {len(primary)} primary claims {primary}", "primary",
                             fix="mark one claim primary = true per scale (the others are Holm-corrected)")
    _check_runs(plan)
    return plan


def _read_scales(check: _Checker, scales_table: Any, plan_name: str
                 ) -> tuple[dict[str, dict[str, Any]], dict[str, tuple[str, ...]], dict[str, bool]]:
    """``[scales.S]``: each scale's settings, the runs it keeps (``runs = [...]``) and ``vmap_seeds``."""
    from motorsynergy.rundata import check_experiment_name

    if not isinstance(scales_table, Mapping) or not scales_table:
        raise check.fail("the plan needs at least one [scales.NAME] table", "scales",
                         fix="add e.g. [scales.quick] epochs = 50")
    scales, scale_runs, scale_vmap = {}, {}, {}
    for scale, table in scales_table.items():
        check_experiment_name(f"{plan_name}-{scale}", where=f"{check.path}: [scales.{scale}]")
        after = _line_of(check.text, scale)
        if isinstance(table, Mapping) and "vmap_seeds" in table:
            if not isinstance(table["vmap_seeds"], bool):
                raise check.fail(f"vmap_seeds in [scales.{scale}] must be true or false, got "
                                 f"{table['vmap_seeds']!r}", "vmap_seeds", fix="vmap_seeds = true", after=after)
            scale_vmap[scale] = table["vmap_seeds"]
            table = {k: v for k, v in table.items() if k != "vmap_seeds"}
        if isinstance(table, Mapping) and "runs" in table:
            kept = table["runs"]
            if not isinstance(kept, list) or not kept or not all(isinstance(r, str) for r in kept):
                raise check.fail(f"runs in [scales.{scale}] must be a non-empty list of run names", "runs",
                                 fix='e.g. runs = ["HC"]', after=after)
            scale_runs[scale] = tuple(kept)
            table = {k: v for k, v in table.items() if k != "runs"}
        scales[scale] = check.settings(table, f"[scales.{scale}]", after=after)
    return scales, scale_runs, scale_vmap


def _read_runs(check: _Checker, items: Any, scales: Mapping[str, Any]) -> list[PlanRun]:
    """``[[runs]]``: name, env id, own settings and per-scale settings; run names must differ as file names."""
    runs = []
    for item in check.names(items, "runs"):
        after = _line_of(check.text, str(item["name"]))
        own = {k: v for k, v in item.items() if k not in _RUN_KEYS and k not in scales}
        per_scale = {s: check.settings(item[s], f"[runs.{s}] of run {item['name']!r}", after)
                     for s in scales if s in item}
        if "env_id" not in item:
            raise check.fail(f"run {item['name']!r} has no env_id", str(item["name"]),
                             fix='add env_id = "HalfCheetah-Energy0-v0" (motorsynergy envs lists them)')
        runs.append(PlanRun(str(item["name"]), str(item["env_id"]),
                            check.settings(own, f"run {item['name']!r}", after), per_scale,
                            str(item.get("description", ""))))
    slugs: dict[str, str] = {}
    for run in runs:  # job logs and status files are named by the slug: two runs must not share one
        slug = run_slug(run.name)
        if slug in slugs:
            raise check.fail(f"runs {slugs[slug]!r} and {run.name!r} would share the job files "
                             f"jobs/{slug}-seed-K.log", run.name,
                             fix="rename one so that the names differ in letters or digits")
        slugs[slug] = run.name
    return runs


def _check_members(check: _Checker, what: str, members: tuple[str, ...], run_names: list[str]) -> None:
    for member in members:
        if member not in run_names:
            raise check.fail(f"{what} names an unknown run {member!r}{did_you_mean(member, run_names)}", member,
                             fix=f"use some of {run_names}")


def _read_groups(check: _Checker, items: Any, run_names: list[str]) -> list[Group]:
    """``[[groups]]``: runs drawn together and the figure kinds (of runs in groups) drawn for them."""
    from motorsynergy.plots.kinds import KINDS

    kinds = [k.name for k in KINDS if k.takes == "groups"]
    groups = []
    for item in check.names(items, "groups"):
        check.keys(item, _GROUP_KEYS, f"group {item['name']!r}")
        members = tuple(str(r) for r in item.get("runs", ()))
        _check_members(check, f"group {item['name']!r}", members, run_names)
        figures = tuple(str(f) for f in item.get("figures", ()))
        for figure in figures:
            if figure not in kinds:
                raise check.fail(f"group {item['name']!r}: unknown figure kind {figure!r}"
                                 f"{did_you_mean(figure, kinds)}", figure, fix=f"use some of {kinds}")
        groups.append(Group(str(item["name"]), members, figures))
    return groups


def _read_claims(check: _Checker, items: Any, run_names: list[str], scales: Mapping[str, Any]) -> list[Claim]:
    """``[[claims]]``: the test, the metric, the runs, the scales and the declared statistical choices."""
    claims = []
    for item in check.names(items, "claims"):
        check.keys(item, _CLAIM_KEYS, f"claim {item['name']!r}")
        after = _line_of(check.text, str(item["name"]))
        test = str(item.get("test", ""))
        if test not in CLAIM_TESTS:
            raise check.fail(f"claim {item['name']!r}: unknown test {test!r}", "test",
                             fix=f"use one of {list(CLAIM_TESTS)}", after=after)
        members = tuple(str(r) for r in item.get("runs", ()))
        _check_members(check, f"claim {item['name']!r}", members, run_names)
        if test in ("greater", "less") and len(members) != 2:
            raise check.fail(f"claim {item['name']!r}: test {test!r} compares exactly two runs", "runs",
                             fix='runs = ["A", "B"] (A greater/less than B)', after=after)
        choices = _claim_choices(check, item, check.text)
        claim_scales = item.get("scales", [])
        if not isinstance(claim_scales, list) or any(sc not in scales for sc in claim_scales):
            raise check.fail(f"claim {item['name']!r}: scales must be a list of the plan's scales", "scales",
                             fix=f"use some of {sorted(scales)}", after=after)
        claims.append(Claim(str(item["name"]), str(item.get("text", "")), test, str(item.get("metric", "")),
                            members, scales=tuple(claim_scales), **choices))
        _check_claim_metric(check, claims[-1], check.text)
    return claims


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
                         f"{did_you_mean(claim.metric, CLAIM_METRICS)}", "metric",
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
                                    f"{did_you_mean(run.env_id, known)}", where=str(plan.path),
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
