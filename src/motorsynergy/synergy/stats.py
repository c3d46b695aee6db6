r"""The statistics of the claims (docs/reproducing.md, 'Claims'): tests across seeds, power, and robustness.

Pure numpy/scipy, like the rest of :mod:`motorsynergy.synergy`. The unit is the seed: one value per
trained run.

* **Correlations across seeds** are averaged on Fisher's :math:`z = \operatorname{artanh} r`, tested with a
  one-sample t test on the z values, and reported back as :math:`r = \tanh \bar z` with the back-transformed
  95 % confidence interval :math:`\tanh(\bar z \pm t_{0.975, n-1}\, s_z/\sqrt n)`.
* **Other metrics** against 0: the one-sample t test :math:`t = \bar x / (s/\sqrt n)`; two runs: Welch's
  test :math:`t = (\bar a - \bar b)/\sqrt{s_a^2/n_a + s_b^2/n_b}` with the Welch–Satterthwaite degrees of freedom.
* **One-sided** p values in both directions (:attr:`TestResult.p_greater`, :attr:`TestResult.p_less`):
  a claim states a direction.
* **Holm's** step-down correction over a family of p values (:func:`holm`).
* **Power** of the one-sided t test from the noncentral t distribution, and the **minimum detectable
  effect** (:func:`mde_one_sample`, :func:`mde_two_sample`): the standardised effect
  :math:`d = \mu/\sigma` found with probability ``power`` at ``n`` seeds.
* **Robustness** of a correlation over checkpoints: Spearman's :math:`\rho` (:func:`spearman`), the
  correlation of successive differences :math:`r(\Delta x, \Delta y)` (:func:`detrended_r`, removes a common
  trend) and the partial correlation given the training step (:func:`partial_r`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

__all__ = [
    "TestResult",
    "detrended_r",
    "fisher_z",
    "holm",
    "mde_one_sample",
    "mde_two_sample",
    "n_for_power",
    "one_sample_test",
    "partial_r",
    "pearson_r",
    "power_one_sample",
    "power_two_sample",
    "spearman",
    "welch_test",
]

#: Largest |r| kept before the z transform (r = +-1 exactly would give an infinite z).
_R_MAX = 1.0 - 1e-12


@dataclass(frozen=True)
class TestResult:
    """One test across seeds: the estimate, its 95 % CI, the t statistic and both one-sided p values."""

    n: tuple[int, ...]
    """Values per side (one side for a test against 0)."""
    estimate: float
    """Mean (back-transformed mean r for correlations; a difference of means for two runs)."""
    ci_low: float
    ci_high: float
    statistic: float
    df: float
    p_greater: float
    """One-sided p of 'the effect is > 0'."""
    p_less: float
    """One-sided p of 'the effect is < 0'."""
    effect_size: float
    """Standardised effect: Cohen's d (d_z on the z scale for correlations), NaN when undefined."""
    sd: float
    """Standard deviation (ddof 1) the effect size is measured in (pooled for two runs; of z for correlations)."""

    def p_toward(self, sign: float) -> float:
        """The one-sided p of an effect of ``sign`` (+1: greater than 0)."""
        return self.p_greater if sign > 0 else self.p_less


def fisher_z(r: Sequence[float] | np.ndarray | float) -> np.ndarray:
    r"""Fisher's :math:`z = \operatorname{artanh}(r)`, with r clipped just inside (-1, 1)."""
    return np.arctanh(np.clip(np.asarray(r, dtype=np.float64), -_R_MAX, _R_MAX))


def _nan_result(n: tuple[int, ...]) -> TestResult:
    nan = math.nan
    return TestResult(n, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan)


def one_sample_test(values: Sequence[float], *, correlations: bool = False, level: float = 0.95) -> TestResult:
    """t test of ``values`` against 0 (on Fisher's z when ``correlations``); NaN for fewer than 2 values."""
    x = np.asarray(values, dtype=np.float64)
    x = fisher_z(x) if correlations else x
    n = int(x.size)
    if n < 2:
        return _nan_result((n,))
    mean, sd = float(x.mean()), float(x.std(ddof=1))
    df = n - 1
    se = sd / math.sqrt(n)
    half = float(stats.t.ppf(0.5 + level / 2, df)) * se
    back = np.tanh if correlations else (lambda v: v)
    if se == 0.0:
        t = math.copysign(math.inf, mean) if mean else math.nan
        p_greater = 0.0 if mean > 0 else 1.0
        p_less = 0.0 if mean < 0 else 1.0
    else:
        t = mean / se
        p_greater, p_less = float(stats.t.sf(t, df)), float(stats.t.cdf(t, df))
    return TestResult((n,), float(back(mean)), float(back(mean - half)), float(back(mean + half)), t, float(df),
                      p_greater, p_less, mean / sd if sd > 0 else math.nan, sd)


def welch_test(a: Sequence[float], b: Sequence[float], *, level: float = 0.95) -> TestResult:
    """Welch's t test of mean(a) - mean(b); NaN for fewer than 2 values on a side."""
    x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    na, nb = int(x.size), int(y.size)
    if na < 2 or nb < 2:
        return _nan_result((na, nb))
    va, vb = float(x.var(ddof=1)), float(y.var(ddof=1))
    diff = float(x.mean() - y.mean())
    se2 = va / na + vb / nb
    pooled = math.sqrt(((na - 1) * va + (nb - 1) * vb) / (na + nb - 2))
    if se2 == 0.0:
        t = math.copysign(math.inf, diff) if diff else math.nan
        return TestResult((na, nb), diff, diff, diff, t, float(na + nb - 2), 0.0 if diff > 0 else 1.0,
                          0.0 if diff < 0 else 1.0, math.nan, pooled)
    df = se2**2 / ((va / na) ** 2 / (na - 1) + (vb / nb) ** 2 / (nb - 1))
    se = math.sqrt(se2)
    t = diff / se
    half = float(stats.t.ppf(0.5 + level / 2, df)) * se
    return TestResult((na, nb), diff, diff - half, diff + half, t, float(df), float(stats.t.sf(t, df)),
                      float(stats.t.cdf(t, df)), diff / pooled if pooled > 0 else math.nan, pooled)


def holm(p_values: Sequence[float]) -> list[float]:
    r"""Holm's step-down adjusted p values: :math:`\tilde p_{(i)} = \max_{j \le i} \min(1, (m - j + 1)\,p_{(j)})`.

    NaN entries are kept as NaN and do not count in m.

    >>> holm([0.01, 0.04, 0.03])
    [0.03, 0.06, 0.06]
    """
    p = np.asarray(p_values, dtype=np.float64)
    out = np.full(p.shape, np.nan)
    finite = np.flatnonzero(np.isfinite(p))
    m = finite.size
    running = 0.0
    for rank, index in enumerate(finite[np.argsort(p[finite], kind="stable")]):
        running = max(running, min(1.0, (m - rank) * float(p[index])))
        out[index] = running
    return [float(round(v, 15)) if math.isfinite(v) else math.nan for v in out]


def power_one_sample(d: float, n: int, alpha: float = 0.05) -> float:
    """Power of the one-sided one-sample t test at level ``alpha`` for a standardised effect ``d`` > 0."""
    if n < 2:
        return math.nan
    df = n - 1
    critical = stats.t.ppf(1 - alpha, df)
    return float(stats.nct.sf(critical, df, d * math.sqrt(n)))


def power_two_sample(d: float, n_a: int, n_b: int, alpha: float = 0.05) -> float:
    """Power of the one-sided two-sample t test (pooled-variance approximation of Welch's) for effect ``d``."""
    if n_a < 2 or n_b < 2:
        return math.nan
    df = n_a + n_b - 2
    critical = stats.t.ppf(1 - alpha, df)
    return float(stats.nct.sf(critical, df, d * math.sqrt(n_a * n_b / (n_a + n_b))))


def _solve_d(power_of: object, power: float) -> float:
    f = power_of  # type: ignore[assignment]
    return float(optimize.brentq(lambda d: f(d) - power, 1e-6, 100.0))  # type: ignore[operator]


def mde_one_sample(n: int, alpha: float = 0.05, power: float = 0.8) -> float:
    """The smallest standardised effect the one-sided one-sample t test finds with probability ``power``."""
    if n < 2:
        return math.nan
    return _solve_d(lambda d: power_one_sample(d, n, alpha), power)


def mde_two_sample(n_a: int, n_b: int, alpha: float = 0.05, power: float = 0.8) -> float:
    """The smallest standardised difference the one-sided two-sample t test finds with probability ``power``."""
    if n_a < 2 or n_b < 2:
        return math.nan
    return _solve_d(lambda d: power_two_sample(d, n_a, n_b, alpha), power)


def n_for_power(d: float, alpha: float = 0.05, power: float = 0.8, n_max: int = 10_000) -> int:
    """The fewest seeds at which the one-sided one-sample t test reaches ``power`` for effect ``d``."""
    if not d > 0:
        return n_max
    for n in range(2, n_max + 1):
        if power_one_sample(d, n, alpha) >= power:
            return n
    return n_max


def pearson_r(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> float:
    """Pearson's r of the points where both are finite (:func:`motorsynergy.synergy.summary.pearson`); NaN for
    fewer than 3 such points or a constant series."""
    from motorsynergy.synergy.summary import pearson

    a, b = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    keep = np.isfinite(a) & np.isfinite(b)
    return pearson(a[keep], b[keep]) if int(keep.sum()) >= 3 else math.nan


def spearman(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> float:
    """Spearman's rho: Pearson's r of the ranks (ties get their mean rank)."""
    a, b = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    keep = np.isfinite(a) & np.isfinite(b)
    return pearson_r(stats.rankdata(a[keep]), stats.rankdata(b[keep]))


def detrended_r(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> float:
    r"""r of successive differences, :math:`r(x_{c+1} - x_c,\; y_{c+1} - y_c)`: two series that only share a
    trend over training give about 0."""
    return pearson_r(np.diff(np.asarray(x, dtype=np.float64)), np.diff(np.asarray(y, dtype=np.float64)))


def partial_r(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray,
              given: Sequence[float] | np.ndarray) -> float:
    r"""The partial correlation of x and y given z:
    :math:`(r_{xy} - r_{xz} r_{yz}) / \sqrt{(1 - r_{xz}^2)(1 - r_{yz}^2)}`; NaN under 4 points."""
    a, b, c = (np.asarray(v, dtype=np.float64) for v in (x, y, given))
    if a.size < 4:
        return math.nan
    rxy, rxz, ryz = pearson_r(a, b), pearson_r(a, c), pearson_r(b, c)
    denom = (1 - rxz**2) * (1 - ryz**2)
    return float((rxy - rxz * ryz) / math.sqrt(denom)) if denom > 0 else math.nan
