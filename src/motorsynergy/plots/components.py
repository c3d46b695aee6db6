"""Figures of one checkpoint's synergies: components W, activations C, original vs reconstructed (D.1, D.2).

D.x labels name the reference's figures (docs/reference.md, 'Reference plots').

The checkpoint's rollouts (``rollouts/<epoch>.npz``) are analysed again with the run's analysis
settings (``run.json``'s ``analysis_agent``; pass ``settings`` for per-experiment overrides) through
:func:`motorsynergy.synergy.analyze_checkpoint`: the same window, phase roll and decompositions whose
areas are in ``synergy.csv``. For the last checkpoint that is exact; earlier checkpoints of
distance-window agents whose episodes are <= 300 steps long start from the initial window length
instead of the one carried over from later checkpoints (the analysis runs final to first).

Spatiotemporal W_k has shape (joints, window steps), unit norm over both; C is one amplitude per
episode. Spatial W_k holds unit-norm joint loadings; C_k(t) its activation per sample.

Signs: a PCA component and its activation are defined up to a common sign; the figures flip each so that
the spatiotemporal amplitudes are positive on average and a spatial synergy's largest loading is positive
(:func:`oriented_factors`). A component with no variance (the data had fewer independent directions) is
marked as such instead of drawing its arbitrary loadings.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from motorsynergy.errors import MotorsynergyError
from motorsynergy.plots.data import Run
from motorsynergy.plots.notes import add_note
from motorsynergy.plots.style import COLUMN, PAGE, color, format_steps, new_figure, shared_legend, styled
from motorsynergy.rundata import load_rollouts, rollout_path
from motorsynergy.synergy.analysis import CheckpointSynergy, analyze_checkpoint
from motorsynergy.synergy.decomposition import flip_signs
from motorsynergy.synergy.settings import AnalysisSettings, analysis_settings

__all__ = [
    "activations",
    "checkpoint_synergy",
    "joint_labels",
    "reconstruction",
    "spatial_components",
    "spatiotemporal_components",
]

#: Gymnasium ids without ``task_info`` and the reference agent whose settings fit them.
_GYMNASIUM_AGENTS = {"HalfCheetah-v4": "HC", "HalfCheetah-v5": "HC"}


def _settings(run: Run) -> AnalysisSettings:
    agent = run.meta.get("analysis_agent") or _GYMNASIUM_AGENTS.get(run.env_id)
    if not agent:
        raise MotorsynergyError(
            "run.json names no analysis_agent",
            where=str(run.path / "run.json"),
            fix="pass the settings explicitly (settings=analysis_settings('HC'))",
        )
    return analysis_settings(str(agent))


@functools.lru_cache(maxsize=16)
def _cached(run: Run, epoch: int, settings: AnalysisSettings) -> CheckpointSynergy:
    path = rollout_path(run.path, epoch)
    return analyze_checkpoint(load_rollouts(path), settings, None, where=str(path))


def checkpoint_synergy(
    run: Run, epoch: int | None = None, settings: AnalysisSettings | None = None
) -> CheckpointSynergy:
    """The analysis of one checkpoint (default: the last one with rollouts), cached per run and epoch."""
    epochs = run.rollout_epochs()
    if not epochs:
        raise MotorsynergyError(
            "no rollouts (rollouts/<epoch>.npz)",
            where=str(run.path),
            fix=f"make them with `motorsynergy collect {run.path}`",
        )
    if epoch is None:
        epoch = epochs[-1]
    if epoch not in epochs:
        raise MotorsynergyError(
            f"no rollouts of epoch {epoch}", where=str(run.path / "rollouts"), fix=f"choose one of {epochs}"
        )
    return _cached(run, int(epoch), settings or _settings(run))


def joint_labels(run: Run, n_joints: int, joint_names: Sequence[str] | None = None) -> list[str]:
    """Joint names (given, or run.json's ``joint_names``), else ``joint 1..D``."""
    names = list(joint_names or run.meta.get("joint_names") or [])
    return names if len(names) == n_joints else [f"joint {d + 1}" for d in range(n_joints)]


#: A component explaining less than this share of the variance (0.1 %) is marked, not drawn: its loadings
#: are arbitrary, noise-like directions (the data had fewer independent directions than components).
_NO_VARIANCE = 1e-3


def oriented_factors(dec: Any, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(W, C, variance share) of the first ``n`` components, each PCA component's sign fixed for display.

    A PCA component and its activation share an arbitrary sign. Spatiotemporal: each is flipped so that
    its mean amplitude over the episodes is positive (positive activations); spatial (centred data, so the
    activations average zero): so that its largest loading is positive. W and C flip together, so every
    reconstruction is unchanged. The share is VAF_k - VAF_(k-1).
    """
    w, c = dec.synergies[:n].copy(), dec.activations[..., :n].copy()
    vaf = dec.r2("vaf")
    share = np.diff(np.concatenate([[0.0], vaf[:n]]))
    if dec.method == "pca":
        if dec.kind == "spatiotemporal":
            signs = np.sign(c.mean(axis=0))
        else:
            signs = flip_signs(w.reshape(n, -1))  # the decompositions' own sign rule
        signs[signs == 0] = 1.0
        w *= signs.reshape((-1,) + (1,) * (w.ndim - 1))
        c *= signs
    return w, c, share


def _percent(share: float) -> str:
    """``69%``; below 1 % one decimal (``0.3%``); below :data:`_NO_VARIANCE` ``<0.1%``."""
    if share < _NO_VARIANCE:
        return "<0.1%"
    return f"{100 * share:.0f}%" if share >= 0.01 else f"{100 * share:.1f}%"


def _no_variance(ax: Any) -> None:
    ax.text(0.5, 0.5, "under 0.1 % of variance:\nno synergy here", transform=ax.transAxes, ha="center",
            va="center",
            fontsize=6.5, color="0.4")


def _title(run: Run, result: CheckpointSynergy) -> str:
    steps = run.env_steps([result.epoch])[0]
    return f"{run.label}, checkpoint {result.epoch} ({format_steps(steps)} env steps)"


def _leading_components(
    run: Run, epoch: int | None, kind: str, n: int, joint_names: Sequence[str] | None,
    settings: AnalysisSettings | None,
) -> tuple[CheckpointSynergy, list[str], np.ndarray, np.ndarray]:
    """The checkpoint's analysis, the joint labels, and W and the variance shares of its first ``n``
    components of ``kind`` (at most as many as there are), signs as :func:`oriented_factors`."""
    result = checkpoint_synergy(run, epoch, settings)
    dec = getattr(result, kind)
    names = joint_labels(run, dec.synergies.shape[1], joint_names)
    w, _, share = oriented_factors(dec, min(n, dec.n_components))
    return result, names, w, share


@styled
def spatial_components(
    run: Run,
    epoch: int | None = None,
    *,
    n: int = 3,
    joint_names: Sequence[str] | None = None,
    settings: AnalysisSettings | None = None,
) -> Figure:
    """The first ``n`` spatial synergies W_k as horizontal bars of joint loadings (D.1 "PCA components")."""
    result, names, w, share = _leading_components(run, epoch, "spatial", n, joint_names, settings)
    n = len(w)
    fig, axes = new_figure(n, width=min(PAGE, 2.3 * n + 0.8), height=0.25 * len(names) + 1.2)
    for k, ax in enumerate(axes):
        gain = share[k]
        if gain < _NO_VARIANCE:
            _no_variance(ax)
        else:
            ax.barh(np.arange(len(names)), w[k], color=color(k))
        ax.set_yticks(np.arange(len(names)), names if k == 0 else [""] * len(names))
        ax.invert_yaxis()
        ax.set_xlim(-1, 1)
        ax.axvline(0, color="0.3", linewidth=0.6)
        ax.set_title(f"W{k + 1} ({_percent(gain)} of variance)")
        ax.set_xlabel("loading")
    fig.suptitle(_title(run, result), fontsize=8)
    return fig


@styled
def spatiotemporal_components(
    run: Run,
    epoch: int | None = None,
    *,
    n: int = 3,
    joint_names: Sequence[str] | None = None,
    settings: AnalysisSettings | None = None,
) -> Figure:
    """The first ``n`` spatiotemporal synergies: column k = W_k, row d = its waveform for joint d (D.2)."""
    result, names, w, share = _leading_components(run, epoch, "spatiotemporal", n, joint_names, settings)
    n, n_joints, steps = w.shape
    fig = Figure(figsize=(min(PAGE, 2.2 * n + 0.8), 0.55 * n_joints + 0.9), layout="constrained")
    grid = fig.subplots(n_joints, n, sharex=True, sharey=True, squeeze=False)
    t = np.arange(steps) + result.window.start
    for k in range(n):
        for d in range(n_joints):
            ax = grid[d, k]
            if share[k] >= _NO_VARIANCE:
                ax.plot(t, w[k, d], color=color(k), linewidth=1.0)
            elif d == 0:
                _no_variance(ax)
            ax.axhline(0, color="0.4", linestyle="--", linewidth=0.5)
            ax.grid(False)
            if k == 0:
                ax.set_ylabel(names[d], rotation=0, ha="right", va="center")
        grid[0, k].set_title(f"W{k + 1} ({_percent(share[k])})")
        grid[-1, k].set_xlabel("step")
    fig.suptitle(_title(run, result) + " (window steps, phase-aligned)", fontsize=8)
    return fig


@styled
def activations(
    run: Run, epoch: int | None = None, *, n: int = 3, settings: AnalysisSettings | None = None
) -> Figure:
    """Activations C: spatiotemporal amplitude per episode (bars) and spatial C_k(t) of episode 1.

    Signs as :func:`oriented_factors` (spatiotemporal amplitudes positive on average); components with no
    variance are left out.
    """
    result = checkpoint_synergy(run, epoch, settings)
    st, sp = result.spatiotemporal, result.spatial
    fig, axes = new_figure(2, width=PAGE, height=2.4)
    n_st = min(n, st.n_components)
    _, st_c, st_share = oriented_factors(st, n_st)
    episodes = np.arange(st.activations.shape[0])
    width = 0.8 / n_st
    for k in range(n_st):
        if st_share[k] < _NO_VARIANCE:
            continue  # no variance: its amplitudes are rounding noise
        axes[0].bar(
            episodes + 1 + (k - (n_st - 1) / 2) * width,
            st_c[:, k],
            width * 0.92,
            color=color(k),
            label=f"synergy {k + 1}",
        )
    axes[0].set_xlabel("episode")
    axes[0].set_ylabel("amplitude")
    axes[0].set_title("spatiotemporal activations")
    axes[0].set_xticks(episodes + 1)
    n_sp = min(n, sp.n_components)
    _, sp_c, sp_share = oriented_factors(sp, n_sp)
    t = np.arange(sp.activations.shape[1]) + result.window.start
    for k in range(n_sp):
        if sp_share[k] >= _NO_VARIANCE:
            axes[1].plot(t, sp_c[0, :, k], color=color(k), linewidth=1.0)
    axes[1].set_xlabel("step")
    axes[1].set_ylabel("activation")
    axes[1].set_title("spatial activations, episode 1")
    shared_legend(fig, axes[0])  # the colours of synergy k are the same in both panels
    fig.suptitle(_title(run, result), fontsize=8)
    return fig


@styled
def reconstruction(
    run: Run,
    epoch: int | None = None,
    *,
    kind: str = "spatiotemporal",
    k: int | None = None,
    joint_names: Sequence[str] | None = None,
    settings: AnalysisSettings | None = None,
) -> Figure:
    """Original (centred) vs rank-k reconstructed actions per joint, mean ± std over episodes (D.1, D.2).

    ``kind``: ``"spatiotemporal"`` (default k = 3) or ``"spatial"`` (default k = 1).
    """
    result = checkpoint_synergy(run, epoch, settings)
    if kind not in ("spatiotemporal", "spatial"):
        raise MotorsynergyError(f"unknown kind {kind!r}", where="kind", fix="use spatiotemporal or spatial")
    dec = result.spatiotemporal if kind == "spatiotemporal" else result.spatial
    k = min(k or (3 if kind == "spatiotemporal" else 1), dec.n_components)
    original, rebuilt = dec.centred, dec.reconstruct(k)
    n_joints = original.shape[2]
    names = joint_labels(run, n_joints, joint_names)
    fig = Figure(figsize=(COLUMN + 0.5, 0.8 * n_joints + 0.8), layout="constrained")
    axes = fig.subplots(n_joints, 1, sharex=True, squeeze=False)[:, 0]
    t = np.arange(original.shape[1]) + result.window.start
    for d, ax in enumerate(axes):
        for data, c, label, style, width in (
            (original, "0.15", "original", "-", 1.8),
            (rebuilt, color(1), f"rank-{k} reconstruction", "--", 1.0),
        ):
            mean, std = data[:, :, d].mean(axis=0), data[:, :, d].std(axis=0)
            ax.plot(t, mean, color=c, linewidth=width, linestyle=style, label=label)
            ax.fill_between(t, mean - std, mean + std, color=c, alpha=0.15, linewidth=0)
        ax.set_ylabel(names[d], rotation=0, ha="right", va="center")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=2)
    axes[-1].set_xlabel("step (window" + (", phase-aligned)" if kind == "spatiotemporal" else ")"))
    vaf = float(dec.r2("vaf")[k - 1])
    fig.suptitle(f"{_title(run, result)}\n{kind}, centred actions, VAF of rank {k}: {vaf:.3f}", fontsize=8)
    if original.shape[0] == 1:
        add_note(fig, "One episode: no spread to show.")
    return fig
