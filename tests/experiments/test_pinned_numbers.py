"""Pinned numbers: a seed-1 training curve and one checkpoint's synergy row, frozen from an earlier version.

Restructurings of the learner loop and the task families must not change a number. This test runs a tiny
experiment end to end (SAC, 64x64 networks with batch 128 (the quick scale's learner), seed 1, 2 epochs of 300
steps on HalfCheetah-Energy0-v0, 5 rollouts of 100 steps per checkpoint, a fixed 40-step analysis window, 4
spatiotemporal components) and compares the progress.csv curve and the synergy.csv row of the final checkpoint
with the values that the code at commit 1e8b871 produced for the same configuration: they were obtained by
running this module as a script (``python tests/experiments/test_pinned_numbers.py`` prints them) on that commit
and copying the output here; two runs, with and without the Makefile's XLA flags, gave identical digits. The
relative tolerance of 1e-9 allows only for the printed precision; a restructuring that changes a summation order
or a random stream fails it.

The digits depend on the CPU's vector instructions (:func:`cpu_class`): XLA compiles for the host, and the
AVX-512 and AVX2 machines this project ran on differ from the first epoch on. So the pins are kept per CPU
class, each taken from 1e8b871 on a machine of that class; on a class with no pins the test says so and how to
add them (it cannot know the numbers).

History: until the learning call took the batch as one packed array (docs/benchmarks.md, section 12), this test
ran 8x8 networks with batch 32 and compared with commit d9f055c, the code before any restructuring; 1e8b871 still
gave d9f055c's digits. The packed batch keeps every number at the shipped scales' learner shapes (64x64 with
batch 128, 256x256 with batch 256: ``scripts/learner_fingerprint.py``) but moves 8x8 with batch 32 by one ulp,
so the pin moved to the quick scale's shape, taken from 1e8b871.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from motorsynergy.experiments import PipelineConfig, Progress, run_pipeline
from motorsynergy.rl import SACConfig, TrainConfig
from motorsynergy.rollouts import CollectConfig

#: progress.csv of seed 1 at commit 1e8b871 (column -> value after each epoch) and the synergy.csv row of its final
#: checkpoint (Checkpoint, Surface Area, P, PI, E, PP, PPI, Spatial area), per CPU class (see :func:`cpu_class`).
PINNED: dict[str, tuple[dict[str, tuple[float, ...]], tuple[str, ...]]] = {
    # the project's development VM of 2026-12-20/21: AMD EPYC with AVX-512
    "x86_64-avx512": (
        {
            "env_steps": (400.0, 700.0),
            "train/episodes": (1.0, 1.0),
            "eval/return_mean": (-2.818064546904899, -0.675495803370653),
            "eval/ori_return_mean": (-2.818064546904899, -0.675495803370653),
            "eval/energy_mean": (0.21294287141064508, 0.0778512434219613),
            "train/critic_loss": (6.321597576141357, 4.057305335998535),
            "train/actor_loss": (-5.356173992156982, -10.081676483154297),
            "train/alpha": (0.951418936252594, 0.865744948387146),
        },
        ("C2", "1.9384510193439912", "-0.7085646445054905", "-5.497439617861458", "0.12888993672678611",
         "-0.5689521474140669", "-4.414248015499462", "4.078438717627195"),
    ),
    # the development VM of 2026-12-21 (second machine): AMD EPYC with AVX2 and FMA, no AVX-512; 1e8b871 and
    # 72eebc8 gave these same digits there, with and without the Makefile's XLA flags
    "x86_64-avx2": (
        {
            "env_steps": (400.0, 700.0),
            "train/episodes": (1.0, 1.0),
            "eval/return_mean": (-2.6143670750720087, -0.6224134345985006),
            "eval/ori_return_mean": (-2.6143670750720087, -0.6224134345985006),
            "eval/energy_mean": (0.17737286032548968, 0.07143592132243433),
            "train/critic_loss": (6.137610912322998, 3.5054609775543213),
            "train/actor_loss": (-5.1797895431518555, -9.72619915008545),
            "train/alpha": (0.951465368270874, 0.8657068014144897),
        },
        ("C2", "1.9705898632468635", "-0.7840340393937906", "-6.152535941376521", "0.12743266302941367",
         "-0.6696129176425951", "-5.2546411706709515", "4.105675031311774"),
    ),
}


def cpu_class() -> str:
    """The CPU's machine and widest vector extension (``x86_64-avx512``, ``x86_64-avx2``, ...).

    Why the pins depend on it: XLA compiles every program for the host CPU, so the same code gives other
    last bits on a CPU with other vector instructions (measured: the AVX-512 and the AVX2 machine above differ
    from the first epoch on, and a chaotic training run makes those bits into another curve). The same code on
    CPUs of one class gave the same digits.
    """
    import platform

    machine = platform.machine()
    flags: set[str] = set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                flags = set(line.split(":", 1)[1].split())
                break
    except OSError:
        pass
    if "avx512f" in flags:
        return f"{machine}-avx512"
    if {"avx2", "fma"} <= flags:
        return f"{machine}-avx2"
    return f"{machine}-other"


def _config(results: Path) -> PipelineConfig:
    train = TrainConfig(env_id="HalfCheetah-Energy0-v0", algo="sac", algo_config=SACConfig(hidden=(64, 64)),
                        seeds=(1,), epochs=2, checkpoint_every=1, experiment="pinned", results=str(results),
                        epoch_length=300, batch_size=128, warmup_steps=100, buffer_size=1000, eval_episodes=1)
    return PipelineConfig(
        train=train,
        collect=CollectConfig(n_episodes=5, n_steps=100, seed=500),
        analysis={"window": "fixed", "start": 0, "length": 40, "desired_dist": None, "x_speed_index": None,
                  "n_episodes": 5, "n_components": 4},
        stages=("train", "collect", "analyze"),
    )


def run_pinned(results: Path) -> tuple[dict[str, tuple[float, ...]], list[str]]:
    config = _config(results)
    run_pipeline(config, progress=Progress(None))
    run = config.run_dirs()[0]
    with open(run / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    curve = {k: tuple(float(r[k]) for r in rows) for k in next(iter(PINNED.values()))[0]}
    with open(run / "synergy.csv", newline="") as f:
        rows = list(csv.reader(f))
    return curve, rows[1]


def test_seed1_curve_and_synergy_row_are_unchanged(tmp_path) -> None:
    host = cpu_class()
    if host not in PINNED:
        pytest.skip(f"no numbers pinned for this CPU class ({host}): run this module as a script on 1e8b871 "
                    "and on this commit (their outputs must be equal), then add them to PINNED")
    pinned_curve, pinned_row = PINNED[host]
    curve, synergy_row = run_pinned(tmp_path)
    for key, want in pinned_curve.items():
        assert curve[key] == pytest.approx(want, rel=1e-9, abs=1e-12), (host, key)
    assert synergy_row[0] == pinned_row[0]
    got = [float(v) for v in synergy_row[1:]]
    assert got == pytest.approx([float(v) for v in pinned_row[1:]], rel=1e-9, abs=1e-12), host


def test_the_pins_of_each_cpu_class_have_the_same_columns() -> None:
    (curve_a, row_a), *others = PINNED.values()
    for curve, row in others:
        assert curve.keys() == curve_a.keys() and len(row) == len(row_a) and row[0] == row_a[0]


if __name__ == "__main__":  # print the numbers to pin: python tests/experiments/test_pinned_numbers.py
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        curve, row = run_pinned(Path(tmp))
    print(cpu_class())
    print(repr(curve))
    print(repr(row))
    sys.exit(0)
