r"""The papers' claims, tested on a plan's runs: ``<experiment>/claims.md`` and ``claims.json``.

A ``[[claims]]`` entry of a plan names a per-run metric, the runs it concerns, a direction and its
declared analysis choices (:class:`motorsynergy.experiments.plan.Claim`). docs/reproducing.md, 'Claims',
explains each in plain words; in short:

* **The unit is the seed.** One value per run folder, from its ``checkpoints.csv``
  (:mod:`motorsynergy.synergy.checkpoints`), after leaving out the checkpoints before ``from_step``
  (and the first ``skip_checkpoints``). ``F*`` metrics are the mean of the last ``final_checkpoints``;
  ``DSA`` = final SA - the first used SA; ``ASA`` = max - min of SA; ``Corr SA_X`` = Pearson's r over the
  used checkpoints, NaN under ``min_checkpoints``.
* **Preconditions: only runs that did the task count.** A run of a speed task (its env has a target
  speed) counts only if its final mean speed is within ``speed_tolerance`` of the target; a development
  claim (Corr, DSA, ASA) counts a run only if it learned: P rose by ``min_rise`` (default per task family,
  :data:`MIN_RISE`) from the first to the final checkpoints.
* **Tests** (:mod:`motorsynergy.synergy.stats`): correlations on Fisher's z, one-sample t against 0;
  two runs with Welch's t. Each run (body) is its own test unless ``pooled``. p is one-sided toward the
  observed effect; the plan's **primary** claim is tested at :data:`ALPHA`, the others' p values are
  Holm-adjusted together. The minimum detectable effect (power :data:`POWER`) is given beside every
  verdict, with the effect and its 95 % CI.
* **Verdicts**: **agrees** (the claimed direction, adjusted p < ALPHA), **disagrees** (the other
  direction, adjusted p < ALPHA), **too noisy to tell**, **precondition not met** (k of n runs did not do
  the task), **too few runs**.
* **Robustness** beside every correlation (not verdicts): Spearman's rho, the trend-removed
  r(ΔSA, ΔX), the partial r given the training step, and r of SA on a fixed window (``SA_fixed``).
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.plan import Claim, Plan

__all__ = ["ALPHA", "CLAIM_METRICS", "MIN_RISE", "POWER", "ClaimTest", "SeedValue", "evaluate_claims"]

#: Significance level of the primary claim and of the Holm family of the others.
ALPHA = 0.05
#: Power at which the minimum detectable effect is given.
POWER = 0.8
#: "Final" metrics: the column of ``checkpoints.csv`` each averages over the last checkpoints.
FINAL_METRICS = {"FSA": "SA", "FSA_fixed": "SA_fixed", "FP": "P", "FPI": "PI", "FE": "E", "FPP": "PP",
                 "FPPI": "PPI", "Fspeed": "speed_m_s", "FEPM": "energy_per_m"}
#: ``Corr SA_X``: the series X correlated with SA over checkpoints.
CORRELATION_TARGETS = ("P", "PI", "E", "PP", "PPI")
#: Every metric a claim may name.
CLAIM_METRICS = (*FINAL_METRICS, "DSA", "ASA", *(f"Corr SA_{x}" for x in CORRELATION_TARGETS))
#: Development metrics: about change over training, so a run must have learned to count.
DEVELOPMENT_METRICS = ("DSA", "ASA", *(f"Corr SA_{x}" for x in CORRELATION_TARGETS))
#: The default least rise of P (first to final checkpoints) for a run to count as having learned, per task
#: family. P is an episode's return without the energy term; for the run families 500 is a mean forward
#: velocity gain of 0.5 over 1 000 steps, for the arm tracking and squat tasks 100 is a tenth of the
#: distance return of a still arm (docs/reproducing.md, 'Preconditions').
MIN_RISE = {"run": 500.0, "locomotion": 500.0, "ant": 500.0, "track": 100.0, "squat": 100.0}
#: Family of a body not in the id table (a user's XML).
DEFAULT_MIN_RISE = 100.0


@dataclass
class SeedValue:
    """One run folder's value of a claim's metric, and whether it did the task."""

    run: str
    seed: int
    folder: str
    value: float
    checkpoints: int
    """Checkpoints used (after from_step / skip_checkpoints)."""
    speed: float = math.nan
    """Mean forward speed over the final checkpoints (m/s)."""
    target_speed: float | None = None
    rise: float = math.nan
    """P at the final checkpoints minus P at the first."""
    energy: float = math.nan
    energy_per_m: float = math.nan
    failed: list[str] = field(default_factory=list)
    """The preconditions this run did not meet (empty: it counts)."""
    note: str = ""
    robustness: dict[str, float] = field(default_factory=dict)


@dataclass
class ClaimTest:
    """One test of a claim: one run (body), the pooled runs, or two runs compared."""

    claim: str
    label: str
    metric: str
    test: str
    primary: bool
    choices: dict[str, Any]
    sides: list[list[SeedValue]]
    n_used: list[int] = field(default_factory=list)
    estimate: float = math.nan
    ci: tuple[float, float] = (math.nan, math.nan)
    statistic: float = math.nan
    effect_size: float = math.nan
    sd: float = math.nan
    """Standard deviation across seeds (of z for correlations; pooled for two runs)."""
    p: float = math.nan
    """One-sided p toward the observed effect."""
    p_adjusted: float = math.nan
    mde: float = math.nan
    """The smallest effect (in the metric's units, r for correlations) found with power 0.8 at this n."""
    mde_d: float = math.nan
    verdict: str = "too few runs"
    reason: str = ""
    robustness: dict[str, dict[str, float]] = field(default_factory=dict)


# ------------------------------------------------------------------------------------------ one seed
@functools.cache
def _task_facts(env_id: str, kwargs_json: str) -> tuple[float | None, str]:
    """(target speed or None, task family) of an env, from the env itself and the id table."""
    from motorsynergy.rl.common.envs import make_env
    from motorsynergy.tasks.registry import ENV_SPECS

    env = make_env(env_id, json.loads(kwargs_json))
    info = getattr(env.unwrapped, "task_info", None)
    env.close()
    spec = ENV_SPECS.get(env_id)
    return getattr(info, "target_speed", None), spec.family if spec is not None else ""


def _used_rows(table: dict[str, np.ndarray], claim: Claim, where: str) -> np.ndarray:
    if claim.from_step and not np.all(np.isfinite(table["env_steps"])):
        raise MotorsynergyError("the run records no env steps per checkpoint, so from_step cannot be applied",
                                where=where, fix="use skip_checkpoints in the claim instead")
    keep = table["env_steps"] >= claim.from_step if claim.from_step else np.ones(table["epoch"].size, bool)
    index = np.flatnonzero(keep)[claim.skip_checkpoints:]
    return index


def seed_value(run: str, seed: int, folder: Path, claim: Claim, env_id: str,
               env_kwargs: dict[str, Any]) -> SeedValue:
    """The claim's metric and preconditions for one run folder."""
    from motorsynergy.synergy.checkpoints import read_checkpoint_table
    from motorsynergy.synergy.stats import detrended_r, partial_r, pearson_r, spearman

    table = read_checkpoint_table(folder)
    rows = _used_rows(table, claim, str(folder))
    used = {c: v[rows] for c, v in table.items()}
    n = int(rows.size)
    final = slice(max(n - claim.final_checkpoints, 0), n)
    out = SeedValue(run, seed, str(folder), math.nan, n)
    if n == 0:
        out.note = "no checkpoint after the left-out ones"
        return out
    metric = claim.metric
    sa = used["SA"]
    if metric in FINAL_METRICS:
        out.value = float(np.mean(used[FINAL_METRICS[metric]][final]))
    elif metric == "DSA":
        out.value = float(np.mean(sa[final]) - sa[0])
    elif metric == "ASA":
        out.value = float(sa.max() - sa.min())
    else:
        target = metric.removeprefix("Corr SA_")
        if n < claim.min_checkpoints:
            out.note = f"{n} checkpoints < min_checkpoints = {claim.min_checkpoints}: no correlation"
        else:
            x = used[target]
            out.value = pearson_r(sa, x)
            out.robustness = {"Spearman rho": spearman(sa, x), "r(dSA, dX)": detrended_r(sa, x),
                              "partial r | step": partial_r(sa, x, used["env_steps"]),
                              "r(SA_fixed, X)": pearson_r(used["SA_fixed"], x)}
    target_speed, family = _task_facts(env_id, json.dumps(env_kwargs, sort_keys=True))
    out.target_speed = target_speed
    out.speed = float(np.mean(used["speed_m_s"][final]))
    out.energy = float(np.mean(used["E"][final]))
    out.energy_per_m = float(np.mean(used["energy_per_m"][final]))
    k = min(claim.final_checkpoints, table["P"].size)
    out.rise = float(np.mean(table["P"][-k:]) - table["P"][0])
    if target_speed:
        tolerance = claim.speed_tolerance * target_speed
        if not abs(out.speed - target_speed) <= tolerance:
            out.failed.append(f"speed {out.speed:.2f} m/s, target {target_speed:g} ± {tolerance:.2g} m/s")
    learned = claim.require_learned if claim.require_learned is not None else metric in DEVELOPMENT_METRICS
    if learned:
        least = claim.min_rise if claim.min_rise is not None else MIN_RISE.get(family, DEFAULT_MIN_RISE)
        if not out.rise >= least:
            out.failed.append(f"P rose {out.rise:.0f} < {least:g} (did not learn)")
    return out


def _seed_values(plan: Plan, scale: str, results: str | Path, name: str, claim: Claim) -> list[SeedValue]:
    run = plan.get_run(name)
    config = plan.pipeline_config(run, scale, results, plan.seeds(run, scale))
    out, seen = [], {}
    for seed, folder in zip(plan.seeds(run, scale), config.run_dirs(), strict=True):
        if not (folder / "synergy.csv").is_file():
            raise MotorsynergyError(f"run {name!r} is not analysed", where=str(folder),
                                    fix="run `motorsynergy reproduce` to the end first")
        real = folder.resolve()
        if real in seen:  # a seed folder that is a link to another: the same run counts once
            out[seen[real]].note += f" (also linked as seed {seed}, counted once)"
            continue
        seen[real] = len(out)
        out.append(seed_value(name, seed, folder, claim, run.env_id, dict(config.train.env_kwargs)))
    return out


# ------------------------------------------------------------------------------------------ one test
def _sides(plan: Plan, scale: str, results: str | Path, claim: Claim) -> list[tuple[str, list[list[SeedValue]]]]:
    values = {name: _seed_values(plan, scale, results, name, claim) for name in claim.runs}
    if claim.test in ("greater", "less"):
        a, b = claim.runs
        return [(f"{a} vs {b}", [values[a], values[b]])]
    if claim.pooled or len(claim.runs) == 1:
        return [(", ".join(claim.runs) + (" (pooled)" if len(claim.runs) > 1 else ""),
                 [[v for name in claim.runs for v in values[name]]])]
    return [(name, [values[name]]) for name in claim.runs]


def _choices(claim: Claim) -> dict[str, Any]:
    """The claim's declared analysis choices (all but ``primary``, which the table shows apart)."""
    from motorsynergy.experiments.plan import CLAIM_CHOICES

    return {k: getattr(claim, k) for k in CLAIM_CHOICES if k != "primary"}


def _test(claim: Claim, label: str, sides: list[list[SeedValue]]) -> ClaimTest:
    from motorsynergy.synergy.stats import one_sample_test, welch_test

    out = ClaimTest(claim.name, label, claim.metric, claim.test, claim.primary, _choices(claim), sides)
    passing = [[v for v in side if not v.failed] for side in sides]
    failed = [v for side in sides for v in side if v.failed]
    values = [[v.value for v in side if math.isfinite(v.value)] for side in passing]
    out.n_used = [len(v) for v in values]
    least = 3 if len(sides) == 1 else 2
    total = sum(len(s) for s in sides)
    if failed and (min(len(p) for p in passing) < least or len(failed) * 2 > total):
        conditions = sorted({"speed" if c.startswith("speed") else "learning" for v in failed for c in v.failed})
        out.verdict = "precondition not met"
        out.reason = (f"{len(failed)} of {total} runs did not do the task ({', '.join(conditions)}): "
                      + "; ".join(f"{v.run} seed {v.seed}: {', '.join(v.failed)}" for v in failed))
        return out
    if min(out.n_used) < least:
        notes = [v.note for p in passing for v in p if not math.isfinite(v.value)]
        out.reason = f"{min(out.n_used)} usable value(s) per side, {least} needed" + (
            f" ({len(notes)} NaN: {notes[0] or 'a constant series'})" if notes else "")
        return out
    correlation = claim.metric.startswith("Corr")
    result = one_sample_test(values[0], correlations=correlation) if len(sides) == 1 else welch_test(*values)
    out.estimate, out.ci, out.statistic = result.estimate, (result.ci_low, result.ci_high), result.statistic
    out.effect_size, out.sd = result.effect_size, result.sd
    observed = 1.0 if result.statistic > 0 else -1.0
    out.p = result.p_toward(observed)
    if failed:
        out.reason = (f"{len(failed)} of {total} runs left out (did not do the task): "
                      + "; ".join(f"{v.run} seed {v.seed}: {', '.join(v.failed)}" for v in failed))
    if correlation:
        out.robustness = _robustness([v for v in passing[0] if math.isfinite(v.value)])
    return out


def _robustness(values: list[SeedValue]) -> dict[str, dict[str, float]]:
    from motorsynergy.synergy.stats import one_sample_test

    out = {}
    for name in ("Spearman rho", "r(dSA, dX)", "partial r | step", "r(SA_fixed, X)"):
        series = [v.robustness[name] for v in values if math.isfinite(v.robustness.get(name, math.nan))]
        result = one_sample_test(series, correlations=True)
        out[name] = {"r": result.estimate, "ci_low": result.ci_low, "ci_high": result.ci_high,
                     "p_greater": result.p_greater, "p_less": result.p_less, "n": float(len(series))}
    return out


def _decide(tests: list[ClaimTest]) -> None:
    """Holm over the secondary tests, the primary at ALPHA; then the verdicts and the MDE."""
    from motorsynergy.synergy.stats import holm, mde_one_sample, mde_two_sample

    secondary = [t for t in tests if not t.primary and math.isfinite(t.p)]
    for test, adjusted in zip(secondary, holm([t.p for t in secondary]), strict=True):
        test.p_adjusted = adjusted
    for test in tests:
        if test.primary:
            test.p_adjusted = test.p
        if not math.isfinite(test.p_adjusted):
            continue
        alpha = ALPHA if test.primary else ALPHA / max(len(secondary), 1)
        test.mde_d = (mde_one_sample(test.n_used[0], alpha, POWER) if len(test.n_used) == 1
                      else mde_two_sample(*test.n_used, alpha, POWER))
        scaled = test.mde_d * test.sd
        test.mde = math.tanh(scaled) if test.metric.startswith("Corr") else scaled
        claimed = 1.0 if test.test in ("positive", "greater") else -1.0
        observed = 1.0 if test.statistic > 0 else -1.0
        if test.p_adjusted < ALPHA:
            test.verdict = "agrees" if observed == claimed else "disagrees"
        else:
            test.verdict = "too noisy to tell"


def evaluate_claims(plan: Plan, scale: str, results: str | Path) -> list[ClaimTest]:
    """Every test of the claims of ``plan`` at ``scale``, decided together (primary, then Holm)."""
    tests = [_test(claim, label, sides) for claim in plan.claims_at(scale)
             for label, sides in _sides(plan, scale, results, claim)]
    _decide(tests)
    return tests


def design_power(plan: Plan, scale: str) -> list[dict[str, Any]]:
    """What each claim test at ``scale`` can detect if every seed does the task: the minimum detectable
    standardised effect d (effect / seed-to-seed sd) at power :data:`POWER`, at the level the test faces
    (:data:`ALPHA` for the primary claim, ALPHA / m, Holm's first step, for the m others)."""
    from motorsynergy.synergy.stats import mde_one_sample, mde_two_sample

    rows = []
    for claim in plan.claims_at(scale):
        seeds = {name: len(plan.seeds(plan.get_run(name), scale)) for name in claim.runs}
        if claim.test in ("greater", "less"):
            a, b = claim.runs
            tests = [(f"{a} vs {b}", [seeds[a], seeds[b]])]
        elif claim.pooled or len(claim.runs) == 1:
            tests = [(", ".join(claim.runs), [sum(seeds.values())])]
        else:
            tests = [(name, [seeds[name]]) for name in claim.runs]
        rows += [{"claim": claim.name, "label": label, "primary": claim.primary, "n": n, "metric": claim.metric}
                  for label, n in tests]
    secondary = sum(not r["primary"] for r in rows)
    for row in rows:
        alpha = ALPHA if row["primary"] else ALPHA / max(secondary, 1)
        n = row["n"]
        row["alpha"] = alpha
        row["mde_d"] = mde_one_sample(n[0], alpha, POWER) if len(n) == 1 else mde_two_sample(*n, alpha, POWER)
    return rows
