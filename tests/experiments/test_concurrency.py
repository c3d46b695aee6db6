"""--jobs auto: the fewest jobs within 5 % of the fastest measured aggregate, measured once and cached."""

from __future__ import annotations

import argparse

import pytest

from motorsynergy.experiments.concurrency import best_jobs, choose_jobs, describe, jobs_argument
from motorsynergy.experiments.plan_file import load_plan


def test_the_fewest_jobs_within_five_percent_of_the_fastest_are_chosen():
    assert best_jobs({1: 100.0, 2: 190.0}) == 2
    assert best_jobs({1: 100.0, 2: 103.0}) == 1  # two contending jobs barely faster than one: one
    assert best_jobs({1: 100.0, 2: 80.0}) == 1
    assert best_jobs({1: 100.0, 2: 180.0, 3: 185.0, 4: 150.0}) == 2


def test_the_measurement_is_cached_per_machine_and_shape(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr("motorsynergy.experiments.concurrency.usable_cores", lambda: 2)
    calls = []

    def runner(plan, job, n, steps):
        calls.append(n)
        return {1: 250.0, 2: 300.0}[n]  # 2 jobs contend: 1.2x, not 2x

    plan = load_plan("paper1")
    jobs, entry = choose_jobs(plan, "quick", str(tmp_path), runner=runner)
    assert (jobs, calls) == (2, [1, 2] * 3) and entry["rates"] == {"1": 250.0, "2": 300.0}  # 3 rounds, interleaved
    again, _ = choose_jobs(plan, "quick", str(tmp_path), runner=runner)
    assert again == 2 and calls == [1, 2] * 3  # from the cache: nothing measured again
    assert "2 side by side: 300 env-steps/s" in describe(jobs, entry)
    monkeypatch.setattr("motorsynergy.experiments.concurrency.usable_cores", lambda: 4)
    assert choose_jobs(plan, "quick", str(tmp_path), measure=False) == (4, None)  # another machine: unknown


def test_each_count_keeps_its_best_interleaved_round_so_a_drift_of_the_machine_is_not_credited_to_it():
    from motorsynergy.experiments.concurrency import measure_concurrency

    speeds = iter([800.0, 820.0, 400.0, 600.0, 820.0, 840.0])  # the machine slows down, then recovers
    result = measure_concurrency(None, None, cores=2, runner=lambda plan, job, n, steps: next(speeds))
    assert result["rates"] == {"1": 820.0, "2": 840.0} and result["best"] == 1  # 1.02x: one job


def test_jobs_argument():
    assert jobs_argument("auto") == "auto" and jobs_argument("3") == 3
    for bad in ("0", "two", "-1"):
        with pytest.raises(argparse.ArgumentTypeError):
            jobs_argument(bad)
