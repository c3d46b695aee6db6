"""``claims.md``: the tested claims of a plan at a scale as Markdown tables a person can read.

Three tables: the verdicts (effect, 95 % CI, one-sided p, Holm-adjusted p, the minimum detectable effect
at power 0.8), the robustness statistics beside every correlation claim, and each run's preconditions
(speed at the final checkpoints, the rise of P, energy and energy per metre). Text from the plan file
is escaped (HTML and table pipes): a plan is data, never markup.
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from motorsynergy.experiments.claims import ALPHA, POWER, ClaimTest, evaluate_claims
from motorsynergy.experiments.plan import Plan

__all__ = ["claims_markdown", "write_claims"]


def _esc(text: str) -> str:
    return html.escape(str(text)).replace("|", "\\|").replace("\n", " ")


def _fmt(x: float | None, digits: int = 3) -> str:
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x:.{digits}g}"


def _p(x: float) -> str:
    if not math.isfinite(x):
        return "—"
    return f"{x:.2g}" if x >= 1e-4 else f"{x:.1e}"


def _choices(test: ClaimTest) -> str:
    c = test.choices
    parts = [test.test]
    if c["from_step"]:
        parts.append(f"from {c['from_step']:,} steps")
    if c["skip_checkpoints"]:
        parts.append(f"first {c['skip_checkpoints']} ckpt(s) left out")
    if test.metric.startswith("Corr"):
        parts.append(f"≥ {c['min_checkpoints']} ckpts")
    else:
        parts.append(f"final = mean of last {c['final_checkpoints']}")
    if c["pooled"]:
        parts.append("pooled")
    return ", ".join(parts)


def _effect(test: ClaimTest) -> str:
    if not math.isfinite(test.estimate):
        return "—"
    name = "mean r" if test.metric.startswith("Corr") else ("difference" if len(test.sides) == 2 else "mean")
    return f"{name} {_fmt(test.estimate)} [{_fmt(test.ci[0])}, {_fmt(test.ci[1])}]"


def _verdict(test: ClaimTest) -> str:
    text = f"**{test.verdict}**"
    if test.verdict == "too noisy to tell" and math.isfinite(test.mde):
        text += f" (MDE {_fmt(test.mde)})"
    return text


def _n(test: ClaimTest) -> str:
    return " vs ".join(f"{used}/{len(side)}" for used, side in zip(test.n_used, test.sides, strict=True))


def claims_markdown(plan: Plan, scale: str, tests: Sequence[ClaimTest]) -> str:
    """The claims of one plan and scale, as Markdown."""
    lines = [
        f"# Claims of {_esc(plan.title)} at scale `{_esc(scale)}`", "",
        f"The unit is the seed. The primary claim is tested at the {ALPHA:.0%} level, the others with Holm's "
        "correction over them; p is one-sided toward the observed effect; MDE is the smallest effect found "
        f"with power {POWER:.1f} at this number of seeds (r for correlations, the metric's units otherwise). "
        "A run counts only if it did the task (preconditions below). docs/reproducing.md, 'Claims', explains "
        "each statistic.", "",
        "| claim | test of | metric (declared choices) | seeds used | effect [95 % CI] | p | p (Holm) "
        "| MDE (power 0.8) | verdict |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for t in tests:
        mark = " (primary)" if t.primary else ""
        lines.append(f"| {_esc(t.claim)}{mark} | {_esc(t.label)} | {_esc(t.metric)} ({_esc(_choices(t))}) "
                     f"| {_n(t)} | {_effect(t)} | {_p(t.p)} | {'—' if t.primary else _p(t.p_adjusted)} "
                     f"| {_fmt(t.mde)} | {_verdict(t)} |")
    reasons = [t for t in tests if t.reason]
    if reasons:
        lines += ["", *[f"- {_esc(t.claim)} ({_esc(t.label)}): {_esc(t.reason)}" for t in reasons]]
    robust = [t for t in tests if t.robustness]
    if robust:
        lines += ["", "## Robustness of the correlations", "",
                  "Mean over seeds (Fisher z) with its 95 % CI and the one-sided p in the claimed direction; "
                  "descriptive, not verdicts. ΔSA, ΔX: successive differences (a shared trend removed); "
                  "partial r: given the training step; SA_fixed: SA on a fixed window.", "",
                  "| claim | test of | Pearson r | Spearman rho | r(ΔSA, ΔX) | partial r given step "
                  "| r(SA_fixed, X) |", "|---|---|---|---|---|---|---|"]
        for t in robust:
            claimed = "p_greater" if t.test in ("positive", "greater") else "p_less"
            cells = [f"{_fmt(r['r'])} [{_fmt(r['ci_low'])}, {_fmt(r['ci_high'])}], p {_p(r[claimed])}"
                     for r in t.robustness.values()]
            lines.append(f"| {_esc(t.claim)} | {_esc(t.label)} | {_effect(t)} | " + " | ".join(cells) + " |")
    lines += ["", "## What each run did (the preconditions)", "",
              "Final = the mean of the claims' last checkpoints. Speed in m/s, E in the papers' energy proxy, "
              "energy per metre = E / distance; rise of P = final P - P at the first checkpoint.", "",
              "| run | seed | final speed (target) | rise of P | final E | E per m | counts for |",
              "|---|---|---|---|---|---|---|"]
    seen: dict[tuple[str, int, str], tuple[Any, list[str]]] = {}
    for t in tests:
        for side in t.sides:
            for v in side:
                entry = seen.setdefault((v.run, v.seed, v.folder), (v, []))
                entry[1].append(f"{t.claim}: {_counts(v)}" + (f" ({v.note.strip()})" if v.note else ""))
    for (run, seed, _), (v, counts) in seen.items():
        target = f" ({v.target_speed:g})" if v.target_speed else ""
        lines.append(f"| {_esc(run)} | {seed} | {_fmt(v.speed)}{target} | {_fmt(v.rise)} | {_fmt(v.energy)} "
                     f"| {_fmt(v.energy_per_m)} | {_esc('; '.join(counts))} |")
    claims = {c.name: c for c in plan.claims}
    lines += ["", *[f"- **{_esc(name)}**: {_esc(claims[name].text)}"
                    for name in dict.fromkeys(t.claim for t in tests)], ""]
    return "\n".join(lines)


def _counts(value: Any) -> str:
    """Whether one run's value enters a claim's test: its preconditions, then whether it has a value at all."""
    if value.failed:
        return "no, " + "; ".join(value.failed)
    return "yes" if math.isfinite(value.value) else "no value"


def write_claims(plan: Plan, scale: str, results: str | Path) -> Path | None:
    """Write ``claims.md`` and ``claims.json`` into the experiment folder; ``None`` if the scale has no claims."""
    from motorsynergy.fileio import atomic_write_text

    if not plan.claims_at(scale):
        return None
    outcome = evaluate_claims(plan, scale, results)
    folder = Path(results) / plan.experiment(scale)
    atomic_write_text(folder / "claims.json", json.dumps(_jsonable([asdict(t) for t in outcome]), indent=2) + "\n")
    return atomic_write_text(folder / "claims.md", claims_markdown(plan, scale, outcome))


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    return value
