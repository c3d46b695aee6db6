"""Benchmark: the synergy analysis of 30 checkpoints x 10 episodes x 1000 steps x 12 joints, both types.

Compares motorsynergy's one-decomposition-per-checkpoint analysis with a naive implementation that, like
the reference (sklearn TruncatedSVD / PCA), re-fits a decomposition for every component count k and scores
each fit by reconstructing the data. Both run in this process, on one core, on the same data; the naive
numbers are checked to agree with ours.

    PYTHONPATH=src python benchmarks/bench_synergy.py [--repeats 5]

Times are the best of several runs, ours and the naive one measured alternately.

Targets (issue 2): ours <= 0.5 s for the whole set, and >= 20x faster than the naive version.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads its BLAS

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from motorsynergy.rundata import Rollouts  # noqa: E402
from motorsynergy.synergy import analysis_settings, analyze_checkpoint, reference_simpson_weights  # noqa: E402

N_CHECKPOINTS, N_EPISODES, N_STEPS, N_JOINTS, OBS_DIM = 30, 10, 1000, 12, 29


def make_data(seed: int = 0) -> list[Rollouts]:
    rng = np.random.default_rng(seed)
    out = []
    t = np.arange(N_STEPS)
    for c in range(N_CHECKPOINTS):
        phase = rng.uniform(0, 2 * np.pi, (N_EPISODES, 1, 1))
        mix = rng.normal(size=(3, N_JOINTS))
        waves = np.stack([np.sin(2 * np.pi * t / p) for p in (20, 13, 7)], axis=-1)  # (T, 3)
        actions = np.tanh(np.sin(phase) * (waves @ mix) + 0.3 * rng.normal(size=(N_EPISODES, N_STEPS, N_JOINTS)))
        obs = rng.normal(size=(N_EPISODES, N_STEPS, OBS_DIM))
        obs[:, :, 14] = 5.0 + rng.normal(size=(N_EPISODES, N_STEPS))
        out.append(Rollouts(actions=actions, observations=obs, lengths=np.full(N_EPISODES, N_STEPS), epoch=c + 1))
    return out


def ours(data: list[Rollouts], settings) -> list[tuple[float, float]]:
    results, carried = [], None
    for ro in reversed(data):
        res = analyze_checkpoint(ro, settings, carried)
        carried = res.window.length
        results.append((res.spatiotemporal.area(), res.spatial.area()))
    return results


def naive(data: list[Rollouts], settings) -> list[tuple[float, float]]:
    """Loop over checkpoints; per k a fresh full SVD (sklearn-like fit) and a reconstruction to score it."""
    results = []
    for ro in reversed(data):
        x = ro.actions[: settings.n_episodes]
        a, length = settings.start, settings.length
        win = x[:, a : a + length]
        n, t, d = win.shape
        rolled = np.stack([np.roll(w, -int(np.argmax(w[:, 0])), axis=0) for w in win])
        centred = rolled - rolled.mean(axis=1, keepdims=True)
        m = centred.transpose(0, 2, 1).reshape(n, d * t)
        r2_st = []
        for k in range(1, settings.n_components + 1):
            _, _, vt = np.linalg.svd(m, full_matrices=False)  # fit with k components
            v_k = vt[:k]
            m_hat = (m @ v_k.T) @ v_k  # transform + inverse_transform
            r2_st.append(1 - np.linalg.norm(m - m_hat) / np.linalg.norm(m - m.mean(axis=0).sum()))
        p = win.reshape(n * t, d)
        p = p - p.mean(axis=0)
        r2_sp = []
        for k in range(1, d + 1):
            mean = p.mean(axis=0)
            _, _, vt = np.linalg.svd(p - mean, full_matrices=False)  # PCA(n_components=k).fit
            w_k = vt[:k]
            p_hat = ((p - mean) @ w_k.T) @ w_k + mean
            r2_sp.append(1 - np.sum((p - p_hat) ** 2) / np.sum((p - mean) ** 2))
        results.append((reference_simpson_weights(len(r2_st)) @ r2_st, reference_simpson_weights(d) @ r2_sp))
    return results


def timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def interleaved_best(fast, slow, rounds: int) -> tuple[float, float]:
    """Best times of ``fast`` and ``slow``, measured alternately so that a change in machine load
    (the benchmark machine is shared) hits both alike."""
    best_fast = best_slow = float("inf")
    for _ in range(rounds):
        best_fast = min(best_fast, *(timed(fast) for _ in range(3)))
        best_slow = min(best_slow, timed(slow))
    return best_fast, best_slow


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="rounds (3 fast runs + 1 naive run each)")
    args = parser.parse_args()
    data = make_data()
    # the heaviest window: every step of every episode (T = 1000, M is 10 x 12000, P is 10000 x 12)
    full = analysis_settings("FC").replace(window="fixed", start=0, length=N_STEPS)
    fc = analysis_settings("FC")  # the reference FC rule: distance window from step 200
    np.testing.assert_allclose(np.array(ours(data, full)), np.array(naive(data, full)), rtol=1e-9)
    t_ours, t_naive = interleaved_best(lambda: ours(data, full), lambda: naive(data, full), args.repeats)
    t_fc = min(timed(lambda: ours(data, fc)) for _ in range(3 * args.repeats))
    print(
        f"data: {N_CHECKPOINTS} checkpoints x {N_EPISODES} episodes x {N_STEPS} steps x {N_JOINTS} joints, "
        "1 thread"
    )
    print(f"ours,  full 1000-step window, both synergy types: {t_ours:.4f} s  (target <= 0.5 s)")
    print(f"naive, refit per k (9 + 12 SVDs per checkpoint):  {t_naive:.4f} s")
    print(f"speed-up: {t_naive / t_ours:.1f}x  (target >= 20x)")
    print(f"ours,  FC distance window (reference settings):    {t_fc:.4f} s")


if __name__ == "__main__":
    main()
