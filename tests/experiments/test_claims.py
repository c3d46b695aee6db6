"""The claims' statistics and preconditions on planted data (hand-built checkpoint tables, no training).

Every statistic is checked against scipy or a direct computation; the power calculation against a
simulation; the preconditions (speed, learning) and the too-few-checkpoints rule through the whole
claims evaluation of a plan."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.claims import evaluate_claims
from motorsynergy.experiments.claims_report import claims_markdown, write_claims
from motorsynergy.experiments.plan_file import load_plan
from motorsynergy.synergy import stats as ms
from motorsynergy.synergy.analysis import SYNERGY_COLUMNS
from motorsynergy.synergy.checkpoints import CHECKPOINT_COLUMNS, write_checkpoint_table
from motorsynergy.synergy.summary import TooFewCheckpointsWarning, run_summary
from motorsynergy.synergy.tables import write_csv


# ------------------------------------------------------------------------------------------ statistics
def test_one_sample_test_matches_scipy():
    x = [0.3, 0.9, 0.5, 1.4, 0.2, 0.8]
    ours = ms.one_sample_test(x)
    assert ours.p_greater == pytest.approx(stats.ttest_1samp(x, 0.0, alternative="greater").pvalue)
    assert ours.p_less == pytest.approx(stats.ttest_1samp(x, 0.0, alternative="less").pvalue)
    ci = stats.ttest_1samp(x, 0.0).confidence_interval(0.95)
    assert (ours.ci_low, ours.ci_high) == pytest.approx((ci.low, ci.high))
    assert ours.effect_size == pytest.approx(np.mean(x) / np.std(x, ddof=1))


def test_correlations_are_averaged_and_tested_on_fisher_z():
    r = [0.9, 0.7, 0.95, 0.8]
    z = np.arctanh(r)
    ours = ms.one_sample_test(r, correlations=True)
    assert ours.estimate == pytest.approx(np.tanh(z.mean()))  # not the raw mean of r
    assert ours.p_greater == pytest.approx(stats.ttest_1samp(z, 0.0, alternative="greater").pvalue)
    ci = stats.ttest_1samp(z, 0.0).confidence_interval(0.95)
    assert (ours.ci_low, ours.ci_high) == pytest.approx((np.tanh(ci.low), np.tanh(ci.high)))
    assert ms.fisher_z(1.0) < np.inf  # r = 1 exactly is clipped, not infinite


def test_welch_matches_scipy_one_sided():
    a, b = [5.0, 5.5, 4.8, 6.1], [3.9, 4.4, 4.0]
    ours = ms.welch_test(a, b)
    assert ours.p_greater == pytest.approx(stats.ttest_ind(a, b, equal_var=False, alternative="greater").pvalue)
    assert ours.p_less == pytest.approx(stats.ttest_ind(a, b, equal_var=False, alternative="less").pvalue)
    ci = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    assert (ours.ci_low, ours.ci_high) == pytest.approx((ci.low, ci.high))


def test_holm_against_its_definition():
    p = [0.01, 0.04, 0.03, 0.2, float("nan")]
    # sorted: 0.01 (x4), 0.03 (x3), 0.04 (x2), 0.2 (x1); running max
    expected = [0.04, 0.09, 0.09, 0.2, float("nan")]
    got = ms.holm(p)
    assert got[:4] == pytest.approx(expected[:4]) and math.isnan(got[4])


def test_robustness_statistics_against_direct_computations():
    rng = np.random.default_rng(3)
    step = np.arange(12.0)
    x, y = step + rng.normal(size=12), step + rng.normal(size=12)
    assert ms.spearman(x, y) == pytest.approx(stats.spearmanr(x, y).statistic)
    assert ms.detrended_r(x, y) == pytest.approx(np.corrcoef(np.diff(x), np.diff(y))[0, 1])
    design = np.column_stack([np.ones(12), step])
    rx = x - design @ np.linalg.lstsq(design, x, rcond=None)[0]
    ry = y - design @ np.linalg.lstsq(design, y, rcond=None)[0]
    assert ms.partial_r(x, y, step) == pytest.approx(np.corrcoef(rx, ry)[0, 1])
    assert math.isnan(ms.pearson_r([1, 2], [2, 1]))  # 2 points: no correlation


def test_power_and_mde_agree_with_a_simulation():
    """At the n that n_for_power promises, a planted effect is found in ~80 % of simulated experiments;
    two seeds fewer, clearly less often."""
    d, alpha = 1.2, 0.05
    n = ms.n_for_power(d, alpha, 0.8)
    assert ms.power_one_sample(d, n, alpha) >= 0.8 > ms.power_one_sample(d, n - 1, alpha)
    assert ms.mde_one_sample(n, alpha, 0.8) <= d < ms.mde_one_sample(n - 1, alpha, 0.8)
    rng = np.random.default_rng(0)

    def rate(k: int) -> float:
        samples = rng.normal(d, 1.0, size=(4000, k))
        t = samples.mean(axis=1) / (samples.std(axis=1, ddof=1) / math.sqrt(k))
        return float(np.mean(t > stats.t.ppf(1 - alpha, k - 1)))

    assert rate(n) == pytest.approx(ms.power_one_sample(d, n, alpha), abs=0.03)
    assert rate(n) >= 0.77 and rate(n - 2) < 0.75


# ------------------------------------------------------------------------------------------ planted runs
PLAN = """[plan]
name = "planted"

[scales.s]
seeds = [1, 2, 3, 4, 5, 6]
epochs = 10
checkpoint_every = 1

[[runs]]
name = "A"
env_id = "HalfCheetah-Energy0-v0"

[[runs]]
name = "B"
env_id = "HalfCheetah-Energy0-v0"
algo = "td3"

[[runs]]
name = "G"
env_id = "FullCheetahHeavy-SymlossG-v4"

[[claims]]
name = "rise"
primary = true
test = "positive"
metric = "Corr SA_P"
runs = ["A"]
from_step = 3000

[[claims]]
name = "more"
test = "greater"
metric = "FSA"
runs = ["A", "B"]

[[claims]]
name = "cheap"
test = "less"
metric = "FE"
runs = ["G", "A"]
"""


def _with_r(p: np.ndarray, r: float) -> np.ndarray:
    """A series whose Pearson r with ``p`` is exactly ``r`` (Gram-Schmidt against 1 and p)."""
    n = p.size
    unit = (p - p.mean()) / np.linalg.norm(p - p.mean())
    other = np.sin(5.0 * np.arange(n))
    other -= other.mean()
    other -= (other @ unit) * unit
    other /= np.linalg.norm(other)
    return 5.0 + r * unit + math.sqrt(1 - r * r) * other


def _fake_run(folder: Path, sa, p, *, speed=5.0, energy=100.0, env_id="HalfCheetah-Energy0-v0") -> None:
    folder.mkdir(parents=True, exist_ok=True)
    seed = int(folder.name.removeprefix("seed-"))
    (folder / "run.json").write_text(json.dumps({"env_id": env_id, "algo": folder.parent.name, "seed": seed,
                                                 "status": "complete", "config": {"epoch_length": 1000}}))
    n = len(sa)
    rows = []
    for i in range(n):
        speed_i = speed[i] if np.ndim(speed) else speed
        rows.append({"epoch": float(i + 1), "env_steps": float((i + 1) * 1000), "SA": float(sa[i]),
                     "SA_fixed": float(sa[i]), "spatial_area": 1.0, "window_length": 100.0,
                     "fixed_window_length": 100.0, "P": float(p[i]), "E": energy, "PI": float(p[i]) / energy,
                     "PP": float(p[i]), "PPI": 0.0, "speed_m_s": speed_i, "distance_m": speed_i * 50.0,
                     "energy_per_m": energy / (speed_i * 50.0), "episode_steps": 1000.0})
    write_checkpoint_table(folder / "checkpoints.csv", rows)
    assert tuple(rows[0]) == CHECKPOINT_COLUMNS
    write_csv(folder / "synergy.csv", SYNERGY_COLUMNS,
              [{"Checkpoint": f"C{i + 1}", "Surface Area": sa[i], "P": p[i], "PI": 0.0, "E": energy, "PP": 0.0,
                "PPI": 0.0, "Spatial area": 1.0} for i in range(n)][::-1])


def _planted(tmp_path: Path, r_of_seed, *, seeds=6, p_rise=3000.0, speed_g=3.0):
    text = PLAN.replace("seeds = [1, 2, 3, 4, 5, 6]", f"seeds = {list(range(1, seeds + 1))}")
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "plan.toml").write_text(text)
    plan = load_plan(tmp_path / "plan.toml")
    for job in plan.jobs("s", tmp_path):
        if job.run == "A":  # checkpoints 3..10 are used (from_step 3000); the first two would spoil r
            p = np.linspace(0.0, p_rise, 8) + 50.0 * np.cos(np.arange(8.0))
            sa = np.concatenate([[9.0, 0.0], _with_r(p, r_of_seed(job.seed))])
            _fake_run(job.run_dir, sa, np.concatenate([[0.0, 5.0], p]), energy=200.0)
        elif job.run == "B":
            _fake_run(job.run_dir, [1.0] * 10, np.linspace(0, 1000, 10), energy=200.0)
        else:
            _fake_run(job.run_dir, [1.0] * 10, np.linspace(0, 3000, 10), speed=speed_g, energy=150.0,
                      env_id=job.config.env_id)
    return plan


def _by_claim(tests):
    return {t.claim: t for t in tests}


def test_a_planted_correlation_is_found_at_the_promised_n_and_missed_below(tmp_path):
    """Per-seed correlations with Fisher z of mean mu and sd sigma, planted exactly: at the n where the
    test's power reaches 0.8 for d = mu / sigma, the claim agrees; at 3 seeds (MDE > d) it is too noisy."""
    mu, sigma = 0.4, 0.4  # d = 1
    offsets = [-1.5, -0.5, 0.5, 1.5, -1.0, 1.0, 0.0, -0.25, 0.25, 0.75, -0.75]
    n = ms.n_for_power(1.0, 0.05, 0.8)

    def r_of(count):
        z = np.array(offsets[:count])
        z = (z - z.mean()) / z.std(ddof=1) * sigma + mu  # sample mean mu, sample sd sigma exactly
        return lambda seed: float(np.tanh(z[seed - 1]))

    found = _by_claim(evaluate_claims(_planted(tmp_path / "n", r_of(n), seeds=n), "s", tmp_path / "n"))["rise"]
    assert found.verdict == "agrees" and found.primary and found.n_used == [n]
    assert found.estimate == pytest.approx(math.tanh(mu))
    few = _by_claim(evaluate_claims(_planted(tmp_path / "few", r_of(3), seeds=3), "s", tmp_path / "few"))["rise"]
    assert few.verdict == "too noisy to tell" and few.mde_d > 1.0 and few.mde > math.tanh(mu)


def test_per_seed_values_and_holm(tmp_path):
    plan = _planted(tmp_path, lambda seed: 0.6 + 0.05 * seed)
    tests = _by_claim(evaluate_claims(plan, "s", tmp_path))
    rise = tests["rise"]
    assert [v.value for v in rise.sides[0]] == pytest.approx([0.6 + 0.05 * s for s in range(1, 7)])
    assert all(v.checkpoints == 8 for v in rise.sides[0])  # from_step 3000: checkpoints 3..10
    assert rise.robustness["Spearman rho"]["n"] == 6
    more, cheap = tests["more"], tests["cheap"]
    assert math.isfinite(more.p) and math.isfinite(cheap.p)
    assert more.p_adjusted == pytest.approx(ms.holm([more.p, cheap.p])[0])
    assert cheap.p_adjusted == pytest.approx(ms.holm([more.p, cheap.p])[1])
    assert rise.p_adjusted == rise.p  # the primary claim is not corrected


def test_a_run_below_its_target_speed_makes_the_claim_precondition_not_met(tmp_path):
    plan = _planted(tmp_path, lambda seed: 0.8, speed_g=1.0)  # the gallop env's target is 3 m/s
    cheap = _by_claim(evaluate_claims(plan, "s", tmp_path))["cheap"]
    assert cheap.verdict == "precondition not met"
    assert "6 of 12 runs did not do the task (speed)" in cheap.reason and "target 3 ± 0.3 m/s" in cheap.reason
    ok = _by_claim(evaluate_claims(_planted(tmp_path / "ok", lambda s: 0.8, speed_g=2.9), "s", tmp_path / "ok"))
    assert ok["cheap"].verdict != "precondition not met"  # within 10 % of 3 m/s


def test_a_run_that_did_not_learn_does_not_count_for_a_development_claim(tmp_path):
    plan = _planted(tmp_path, lambda seed: 0.8, p_rise=0.0)  # P never rises by 500
    rise = _by_claim(evaluate_claims(plan, "s", tmp_path))["rise"]
    assert rise.verdict == "precondition not met" and "learning" in rise.reason
    path = write_claims(plan, "s", tmp_path)
    assert "**precondition not met**" in path.read_text()
    assert json.loads(path.with_suffix(".json").read_text())[0]["verdict"] == "precondition not met"


def test_a_correlation_through_too_few_checkpoints_is_nan_with_a_note(tmp_path):
    text = PLAN.replace("from_step = 3000", "from_step = 9000")  # leaves 2 checkpoints
    (tmp_path / "plan.toml").write_text(text)
    plan = load_plan(tmp_path / "plan.toml")
    for job in plan.jobs("s", tmp_path):
        _fake_run(job.run_dir, np.arange(10.0), np.arange(10.0) * 1000, speed=3.0, env_id=job.config.env_id)
    rise = _by_claim(evaluate_claims(plan, "s", tmp_path))["rise"]
    assert all(math.isnan(v.value) and "2 checkpoints < min_checkpoints = 5" in v.note for v in rise.sides[0])
    assert rise.verdict == "too few runs" and "NaN" in rise.reason
    markdown = claims_markdown(plan, "s", evaluate_claims(plan, "s", tmp_path))
    assert "rise: no value (2 checkpoints &lt; min_checkpoints = 5" in markdown  # never "yes" without a value
    table = {"Surface Area": np.array([1.0, 2.0]),
             **{k: np.array([1.0, 3.0]) for k in ("P", "PI", "E", "PP", "PPI")}}
    with pytest.warns(TooFewCheckpointsWarning):
        row = run_summary("two", table)
    assert math.isnan(row["Corr SA_P"]) and row["FSA"] == 2.0


def test_claims_md_escapes_plan_text(tmp_path):
    plan = _planted(tmp_path, lambda seed: 0.8)
    (tmp_path / "plan.toml").write_text((tmp_path / "plan.toml").read_text().replace(
        'name = "more"', 'name = "more"\ntext = "<img src=x onerror=alert(1)> | x"'))
    plan = load_plan(tmp_path / "plan.toml")
    text = write_claims(plan, "s", tmp_path).read_text()
    assert "<img" not in text and "&lt;img src=x onerror=alert(1)&gt; \\| x" in text


@pytest.mark.parametrize(("change", "message"), [
    (("primary = true", 'primary = "yes"'), "primary must be true or false"),
    (("from_step = 3000", "from_step = 3000.5"), "from_step must be a whole number"),
    (('name = "more"', 'name = "more"\nprimary = true'), "2 primary claims"),
    (('metric = "FSA"', 'metric = "FSAA"'), "did you mean 'FSA'"),
    (('runs = ["A"]\nfrom_step', 'runs = ["A", "B"]\nfrom_step'), "a primary claim is one test"),
    (("checkpoint_every = 1", 'checkpoint_every = 1\nruns = ["Z"]'), "keeps an unknown run 'Z'"),
])
def test_bad_claims_fail_when_the_plan_is_loaded(tmp_path, change, message):
    (tmp_path / "plan.toml").write_text(PLAN.replace(*change))
    with pytest.raises(MotorsynergyError, match=message):
        load_plan(tmp_path / "plan.toml")


def test_a_scale_keeps_some_runs_and_only_their_claims(tmp_path):
    text = PLAN.replace("checkpoint_every = 1", 'checkpoint_every = 1\nruns = ["A"]')
    (tmp_path / "plan.toml").write_text(text)
    plan = load_plan(tmp_path / "plan.toml")
    assert {j.run for j in plan.jobs("s", tmp_path)} == {"A"}
    assert [c.name for c in plan.claims_at("s")] == ["rise"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_plan("paper1")  # the shipped plans load cleanly


def test_a_seed_folder_linked_to_another_counts_once(tmp_path):
    import shutil

    plan = _planted(tmp_path, lambda seed: 0.7 + 0.03 * seed)
    run = next(j.run_dir for j in plan.jobs("s", tmp_path) if j.run == "A" and j.seed == 2)
    shutil.rmtree(run)
    run.symlink_to(run.parent / "seed-1", target_is_directory=True)
    rise = _by_claim(evaluate_claims(plan, "s", tmp_path))["rise"]
    assert len(rise.sides[0]) == 5 and "also linked as seed 2, counted once" in rise.sides[0][0].note


def test_an_edited_plan_summarises_and_reports_exactly_its_runs(tmp_path):
    """Seeds 1-6 were run, then the plan was edited to seeds [1, 2, 3]: the tables hold 3 seeds per run."""
    import csv

    from motorsynergy.experiments.reproduce import finish_plan

    _planted(tmp_path, lambda seed: 0.8)
    (tmp_path / "plan.toml").write_text(PLAN.replace("seeds = [1, 2, 3, 4, 5, 6]", "seeds = [1, 2, 3]"))
    plan = load_plan(tmp_path / "plan.toml")
    experiment = tmp_path / plan.experiment("s")
    finish_plan(plan, "s", tmp_path)
    with open(experiment / "summary" / "HalfCheetah-Energy0-v0" / "process_all_surface.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6  # runs A and B, 3 seeds each (12 folders exist)
    page = (experiment / "report.html").read_text()
    assert "9 run folder(s)" in page and "not in the plan" in page and "seed-4" in page
    assert _by_claim(evaluate_claims(plan, "s", tmp_path))["rise"].sides[0].__len__() == 3
