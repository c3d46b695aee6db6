"""The figure of a saved synergy file (``synergy --save-synergies FILE.npz``): W, C and the VAF curve.

For the EMG or motion-capture user, whose synergies come from recordings rather than from a run:

* **W per channel** -- spatial (PCA or NMF): one bar per channel for each synergy; spatiotemporal: each
  synergy's (channel x time) waveform as a heat map; temporal: each synergy's waveform;
* **C** -- spatial: each synergy's activation over time, the mean over episodes with a band of one
  standard deviation; spatiotemporal: each episode's amplitude; temporal: each joint's amplitude;
* **VAF by number of synergies** -- the curve of the file (VAF = 1 - SSE / SST of the decomposed data),
  the chosen k marked and the 90 % line the VAF criterion uses.

Sign convention (PCA only; NMF factors are non-negative): a PCA synergy and its activation are defined up
to a common sign, so each synergy is flipped to make its largest loading positive (W and C together; the
product, hence the reconstruction, is unchanged).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from motorsynergy.plots.style import PAGE, color
from motorsynergy.synergy.decomposition import flip_signs

__all__ = ["draw_synergy_file", "oriented"]


def oriented(w: np.ndarray, c: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """Flip each synergy (first axis of ``w``, last of ``c``) so that its largest-magnitude loading is positive."""
    signs = flip_signs(w.reshape(w.shape[0], -1))  # the decompositions' own sign rule
    w = w * signs.reshape((-1,) + (1,) * (w.ndim - 1))
    c = c * signs
    return w, c


def draw_synergy_file(data: dict[str, Any], channel_names: Sequence[str] | None = None,
                      title: str | None = None) -> Figure:
    """The three panels of a :func:`motorsynergy.synergy.tool.load_synergies` dict (module docstring)."""
    kind, method, k = data["kind"], data["method"], int(data["k"])
    w, c = np.asarray(data["W"], float), np.asarray(data["C"], float)
    if method == "pca":
        w, c = oriented(w, c, kind)
    vaf = np.asarray(data["vaf"], float)
    fig = Figure(figsize=(PAGE, 2.8), layout="constrained")
    grid = fig.add_gridspec(1, 3, width_ratios=(1.3, 1.3, 1.0))
    _draw_w(fig, grid[0], w, kind, channel_names)
    _draw_c(fig.add_subplot(grid[1]), c, kind)
    _draw_vaf(fig.add_subplot(grid[2]), vaf, k)
    fig.suptitle(title or f"{kind} {method.upper()} synergies, k = {k}", fontsize=9)
    return fig


def _labels(n: int, names: Sequence[str] | None) -> list[str]:
    return list(names) if names is not None and len(names) == n else [f"ch {i + 1}" for i in range(n)]


def _draw_w(fig: Figure, cell: Any, w: np.ndarray, kind: str, names: Sequence[str] | None) -> None:
    k = w.shape[0]
    if kind == "spatiotemporal":  # (k, channels, steps): one heat map per synergy
        sub = cell.subgridspec(k, 1, hspace=0.05)
        limit = float(np.abs(w).max()) or 1.0
        for i in range(k):
            ax = fig.add_subplot(sub[i])
            ax.imshow(w[i], aspect="auto", cmap="RdBu_r", vmin=-limit, vmax=limit, interpolation="nearest")
            ax.set_yticks([])
            ax.set_ylabel(f"W{i + 1}", rotation=0, ha="right", va="center", fontsize=7)
            if i < k - 1:
                ax.set_xticks([])
            else:
                ax.set_xlabel("step (rows: channels)", fontsize=7)
            if i == 0:
                ax.set_title("W: synergies", fontsize=8)
        return
    ax = fig.add_subplot(cell)
    if kind == "temporal":  # (k, steps) waveforms
        for i in range(k):
            ax.plot(w[i], color=color(i), lw=1.0, label=f"W{i + 1}")
        ax.set_xlabel("step")
    else:  # spatial (k, channels): grouped bars
        n = w.shape[1]
        width = 0.8 / k
        x = np.arange(n)
        for i in range(k):
            ax.bar(x + (i - (k - 1) / 2) * width, w[i], width, color=color(i), label=f"W{i + 1}")
        ax.set_xticks(x, _labels(n, names), rotation=45 if n > 6 else 0, ha="right" if n > 6 else "center",
                      fontsize=7)
        ax.axhline(0.0, color="0.3", lw=0.5)
    ax.set_title("W: weight per channel" if kind != "temporal" else "W: waveforms", fontsize=8)
    low, high = ax.get_ylim()
    ax.set_ylim(low, high + 0.3 * (high - low))  # room for the legend above the bars
    ax.legend(fontsize=6, ncols=min(k, 4), frameon=False, loc="upper center")


def _draw_c(ax: Any, c: np.ndarray, kind: str) -> None:
    k = c.shape[-1]
    if kind == "spatial":  # (episodes, steps, k)
        mean, std = c.mean(axis=0), c.std(axis=0)
        t = np.arange(c.shape[1])
        for i in range(k):
            ax.plot(t, mean[:, i], color=color(i), lw=1.0, label=f"C{i + 1}")
            if c.shape[0] > 1:
                ax.fill_between(t, mean[:, i] - std[:, i], mean[:, i] + std[:, i], color=color(i), alpha=0.2, lw=0)
        ax.set_xlabel("step")
        ax.set_title("C over time" + (f" (mean ± sd, {c.shape[0]} episodes)" if c.shape[0] > 1 else ""),
                     fontsize=8)
    else:  # spatiotemporal (episodes, k) or temporal (episodes, joints, k): amplitude per episode
        values = c if c.ndim == 2 else c.mean(axis=1)
        x = np.arange(values.shape[0])
        for i in range(k):
            ax.plot(x, values[:, i], "o-", color=color(i), ms=3, lw=0.8, label=f"C{i + 1}")
        ax.set_xlabel("episode")
        ax.set_title("C: amplitude per episode" + (" (mean over joints)" if c.ndim == 3 else ""), fontsize=8)
    ax.axhline(0.0, color="0.3", lw=0.5)
    low, high = ax.get_ylim()
    ax.set_ylim(low, high + 0.3 * (high - low))
    ax.legend(fontsize=6, ncols=min(k, 4), frameon=False, loc="upper center")


def _draw_vaf(ax: Any, vaf: np.ndarray, k: int) -> None:
    n = np.arange(1, vaf.size + 1)
    ax.plot(n, vaf, "o-", color="0.2", ms=3, lw=1.0)
    ax.axhline(0.9, color="0.5", lw=0.6, ls="--")
    ax.text(n[-1], 0.9, "90 %", fontsize=6, ha="right", va="bottom", color="0.4")
    ax.plot([k], [vaf[k - 1]], "o", color=color(0), ms=7, mfc="none", mew=1.5, label=f"k = {k}")
    ax.set_xticks(n if n.size <= 10 else n[::2])
    ax.set_ylim(min(0.0, float(vaf.min())), 1.02)
    ax.set_xlabel("number of synergies")
    ax.set_ylabel("VAF")
    ax.set_title("VAF by number of synergies", fontsize=8)
    ax.legend(fontsize=6, frameon=False, loc="lower right")
