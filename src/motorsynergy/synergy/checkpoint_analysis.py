"""The analysis of one checkpoint's rollouts (the reference recipe, docs/reference.md, 'Analysis'): the first
``n_episodes`` episodes, the end-aligned trim of unequal episodes, the window, the phase roll, one SVD for the
spatiotemporal curve and one eigendecomposition for the spatial curve, and the fixed robustness window.

The analysis contract (docs/synergy.md, 'The analysis contract'): the distance window sums episode 0's root x
velocity, read from the recorded info term ``root_x_velocity`` (:data:`motorsynergy.infokeys.ROOT_X_VELOCITY`),
which every body with a root records. Only rollout files without it (collected by an older motorsynergy, or
imported from the reference system, which kept observations only) fall back to the observation index
``AnalysisSettings.x_speed_index``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.infokeys import ROOT_X_VELOCITY
from motorsynergy.rundata import Rollouts
from motorsynergy.synergy.decompose import SynergyDecomposition, spatial_synergy, spatiotemporal_synergy
from motorsynergy.synergy.preprocess import (
    Window,
    check_episodes,
    distance_window_length,
    end_align,
    phase_align,
    place_window,
)
from motorsynergy.synergy.settings import AnalysisSettings

__all__ = ["CheckpointSynergy", "analyze_checkpoint", "forward_velocity"]


@dataclass(frozen=True, eq=False)
class CheckpointSynergy:
    """The analysis of one checkpoint."""

    epoch: int
    window: Window
    common_length: int
    """m (docs/reference.md, 'Unequal episode lengths') as used by the window rule (the shortest episode;
    ``max_length`` for equal-length files)."""
    spatiotemporal: SynergyDecomposition
    spatial: SynergyDecomposition
    fixed_window: Window | None = None
    """The robustness window (:attr:`AnalysisSettings.robust_length` steps from ``start``)."""
    fixed: SynergyDecomposition | None = None
    """The spatiotemporal decomposition on :attr:`fixed_window` (``SA_fixed``)."""


def forward_velocity(rollouts: Rollouts, settings: AnalysisSettings, n: int, *, where: str) -> np.ndarray:
    """The root x velocity of the first ``n`` episodes, shape (n, n_steps): the ``root_x_velocity`` info term,
    else (older or imported files) the observation entry ``settings.x_speed_index``."""
    recorded = rollouts.info.get(ROOT_X_VELOCITY)
    if recorded is not None:
        return np.asarray(recorded, dtype=np.float64)[:n]
    observations = np.asarray(rollouts.observations)[:n]
    index = settings.x_speed_index
    if index is None:
        raise MotorsynergyError(
            f"the distance window needs the root x velocity: the rollouts have no {ROOT_X_VELOCITY!r} info term "
            f"and the settings of {settings.agent!r} name no x_speed_index",
            where=where,
            fix="collect the checkpoint again with this version (it records the term), or override x_speed_index",
        )
    if int(index) >= observations.shape[2]:
        raise MotorsynergyError(
            f"x_speed_index {index} is beyond the observation size {observations.shape[2]}",
            where=where,
            fix="check run.json's analysis_agent, or override x_speed_index",
        )
    return observations[:, :, int(index)]


def _episodes(rollouts: Rollouts, settings: AnalysisSettings, where: str
              ) -> tuple[np.ndarray, np.ndarray | None, int]:
    """The analysed episodes' actions and (distance rule) root x velocity, end-aligned if ragged, and m."""
    n = min(settings.n_episodes, rollouts.n_episodes)
    actions = np.asarray(rollouts.applied_actions)[:n]
    lengths = rollouts.lengths[:n]
    if actions.shape[2] != settings.n_joints:
        raise MotorsynergyError(
            f"actions have {actions.shape[2]} joints, the settings of {settings.agent!r} "
            f"expect {settings.n_joints}",
            where=where,
            fix="check run.json's analysis_agent, or override n_joints",
        )
    velocity = forward_velocity(rollouts, settings, n, where=where)[:, :, None] if settings.window == "distance" \
        else None
    # ragged: end-aligned trim to the shortest episode (docs/reference.md, 'Unequal episode lengths')
    if np.unique(lengths).size > 1:
        actions = end_align(actions, lengths)
        velocity = None if velocity is None else end_align(velocity, lengths)
        m_rule = int(lengths.min())
    else:  # equal lengths: the reference takes m = max_length whatever the true length (see above)
        actions = actions[:, : lengths[0]]
        velocity = None if velocity is None else velocity[:, : lengths[0]]
        m_rule = settings.max_length
    return check_episodes(actions, where=where), velocity, m_rule


def _window_length(settings: AnalysisSettings, velocity: np.ndarray | None, m_rule: int,
                   previous_length: int | None, where: str) -> int:
    """The window length: fixed, or the distance rule on episode 0 (the carried length for m <= 300)."""
    if settings.window != "distance":
        return int(settings.length)  # type: ignore[arg-type]
    if m_rule <= settings.carry_threshold:
        return settings.initial_length if previous_length is None else int(previous_length)
    assert velocity is not None
    first = check_episodes(velocity[:1], where=where, name="root x velocity")
    return distance_window_length(first[0, :, 0], settings.start, float(settings.desired_dist))


def _cut(actions: np.ndarray, window: Window, where: str) -> np.ndarray:
    """The window's steps of every episode; a window that does not fit the episodes is refused."""
    win = actions[:, window.start : window.start + window.length]
    # equal-length episodes shorter than max_length (docs/reference.md, 'Unequal episode lengths')
    if 0 < win.shape[1] < window.length:
        raise MotorsynergyError(
            f"the analysis window [{window.start}, {window.start + window.length}) does not fit episodes of "
            f"{actions.shape[1]} steps (only {win.shape[1]} steps would be analysed)",
            where=where,
            fix=f"collect episodes of at least {window.start + window.length} steps, or choose a window that "
            "fits (analysis start/length)",
        )
    if win.shape[1] == 0:
        raise MotorsynergyError(
            f"the analysis window [{window.start}, {window.start + window.length}) is empty: episodes have "
            f"{actions.shape[1]} steps",
            where=where,
            fix="lower the window start (--start) or collect longer episodes",
        )
    return win


def analyze_checkpoint(
    rollouts: Rollouts,
    settings: AnalysisSettings,
    previous_length: int | None = None,
    *,
    where: str = "rollouts",
) -> CheckpointSynergy:
    """Analyse one checkpoint's rollouts with the reference rules (docs/reference.md, 'Unequal episode
    lengths', 'Simpson weights').

    ``previous_length`` is the window length left by the previously processed checkpoint (the
    reference carried it over when the common episode length m <= ``settings.carry_threshold``);
    ``None`` means ``settings.initial_length``. The result's ``window.length`` is the value to carry on.
    """
    actions, velocity, m_rule = _episodes(rollouts, settings, where)
    length = _window_length(settings, velocity, m_rule, previous_length, where)
    window = place_window(m_rule, length, settings.start, settings.n_components, max_length=settings.max_length)
    win = _cut(actions, window, where)
    aligned = win if settings.align_joint is None else phase_align(win, settings.align_joint)
    spatiotemporal = spatiotemporal_synergy(aligned, window.n_components, where=where)
    fixed_window, fixed = window, spatiotemporal
    if settings.window == "distance":  # the robustness window: the same length at every checkpoint
        fixed_window = place_window(m_rule, settings.robust_length, settings.start, settings.n_components,
                                    max_length=settings.max_length)
        fixed_win = actions[:, fixed_window.start : fixed_window.start + fixed_window.length]
        fixed = None
        if fixed_win.shape[1] == fixed_window.length:
            if settings.align_joint is not None:
                fixed_win = phase_align(fixed_win, settings.align_joint)
            fixed = spatiotemporal_synergy(fixed_win, fixed_window.n_components, where=where)
    return CheckpointSynergy(
        epoch=int(rollouts.epoch),
        window=window,
        common_length=m_rule,
        spatiotemporal=spatiotemporal,
        spatial=spatial_synergy(win, where=where),
        fixed_window=fixed_window,
        fixed=fixed,
    )
