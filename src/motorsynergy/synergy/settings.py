"""Per-agent analysis settings of the reference system (docs/reference.md, 'Synergy settings table'), for every
agent of the three papers.

Why a table: the reference kept these numbers in ``commons.agent_info_dict`` and read them by the
agent abbreviation of the collected file names (``HC``, ``FCheavy``, ``VA6dof``, ...). The same keys
are used here, so ``run.json``'s ``analysis_agent`` selects the row. Every field can be overridden per
experiment with :func:`analysis_settings` keywords or :meth:`AnalysisSettings.replace`.

Window rules (docs/reference.md, 'Synergy settings table'):

* ``"distance"``: the window starts at ``start`` and is as long as it takes episode 0's root x velocity
  (the ``root_x_velocity`` info term; ``observations[0, :, x_speed_index]`` in older files) to add up to
  ``desired_dist`` (velocity x steps; times ``dt`` gives metres), capped at ``m - 1 - start``. For
  ``m <= 300`` the previous checkpoint's length is kept.
* ``"fixed"``: the window is ``[start, start + length)``.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass
from typing import Any, Literal

from motorsynergy.errors import MotorsynergyError

__all__ = ["AGENTS", "AnalysisSettings", "analysis_settings", "known_agents"]


@dataclass(frozen=True)
class AnalysisSettings:
    """How one agent's checkpoints are analysed (reference ``agent_info_dict`` row plus the constants of
    docs/reference.md, 'Synergy settings table')."""

    agent: str
    """Reference abbreviation, e.g. ``"HC"``, ``"FCheavy"``, ``"VA6dof"``."""
    n_joints: int
    """Action dimension D (``total_vec``)."""
    window: Literal["distance", "fixed"]
    """Window rule: ``"distance"`` (x-velocity sum from ``start``) or ``"fixed"`` (``[start, start+length)``)."""
    start: int
    """First step of the window, t_s (``truncated_start``)."""
    length: int | None = None
    """Window length T of the fixed rule (``dll``); ``None`` for the distance rule."""
    desired_dist: float | None = None
    """Distance d* of the distance rule, in velocity x steps (``desired_dist``)."""
    x_speed_index: int | None = None
    """Observation index of the root x velocity (``qvel[0]``): read by the distance rule only for rollout files
    without the ``root_x_velocity`` info term (older files, data imported from the reference system); new
    agents need not set it (docs/synergy.md, 'The analysis contract')."""
    checkpoints: tuple[int, int, int] = (100, 100, 3000)
    """Checkpoint grid ``(begin, step, final)``, both ends included."""
    dt: float = 0.05
    """Control period in seconds (converts ``desired_dist`` to metres)."""
    n_episodes: int = 10
    """Episodes analysed per checkpoint (the first ``n_episodes``; reference ``num_epi``)."""
    n_components: int = 9
    """Spatiotemporal component count K_st (``ori_total_vec_rsq`` = N - 1)."""
    max_length: int = 1000
    """Episode length limit; equal-length files are treated as this long for the window rule
    (docs/reference.md, 'Unequal episode lengths')."""
    initial_length: int = 50
    """Window length carried into the first checkpoint with ``m <= 300`` (``desired_length``)."""
    carry_threshold: int = 300
    """Common length at or below which the distance rule keeps the previous window length."""
    align_joint: int | None = 0
    """Joint whose argmax starts each episode's window (docs/reference.md, 'Phase alignment'); ``None``
    disables the roll."""
    div_rate: float = 0.4
    """Relative jump of P above which a checkpoint counts as divergent (docs/reference.md, 'Divergence
    removal')."""
    fixed_check_length: int = 100
    """Length of the robustness window of the distance rule: ``SA_fixed`` in ``checkpoints.csv`` is the
    spatiotemporal area on ``[start, start + fixed_check_length)`` at every checkpoint, so that a window
    shrinking as the agent speeds up (the distance rule) cannot by itself raise SA (docs/reproducing.md,
    'Robustness'). 100 steps is the distance window of a cheetah running at 5 m/s. Fixed-rule agents use
    their own window (``SA_fixed == SA``)."""

    @property
    def robust_length(self) -> int:
        """The window length of ``SA_fixed``: the fixed rule's own, else :attr:`fixed_check_length`."""
        return int(self.length) if self.window == "fixed" else int(self.fixed_check_length)

    def __post_init__(self) -> None:
        where = f"analysis settings for {self.agent!r}"
        if self.window not in ("distance", "fixed"):
            raise MotorsynergyError(f"window must be 'distance' or 'fixed', got {self.window!r}", where=where)
        if self.window == "fixed" and (self.length is None or self.length < 1):
            raise MotorsynergyError(
                f"the fixed window needs length >= 1, got {self.length}", where=where, fix="set length=T"
            )
        if self.window == "distance" and self.desired_dist is None:
            raise MotorsynergyError(
                "the distance window needs desired_dist",
                where=where,
                fix="set desired_dist, or use window='fixed' with a length",
            )
        if self.start < 0 or self.n_joints < 1 or self.n_episodes < 1 or self.n_components < 1:
            raise MotorsynergyError(
                f"start, n_joints, n_episodes, n_components must be >= 0/1, got {self.start}, "
                f"{self.n_joints}, {self.n_episodes}, {self.n_components}",
                where=where,
            )
        begin, step, final = self.checkpoints
        if step < 1 or begin > final:
            raise MotorsynergyError(f"bad checkpoint grid {self.checkpoints}", where=where)

    def replace(self, **changes: Any) -> AnalysisSettings:
        """A copy with some fields changed (validated again)."""
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise MotorsynergyError(
                f"unknown analysis setting(s) {unknown}",
                where="analysis settings override",
                fix=f"use one of {[f.name for f in dataclasses.fields(self)]}",
            )
        return dataclasses.replace(self, **changes)


def _dist(
    agent: str,
    d: int,
    speed_index: int,
    *,
    start: int = 200,
    dist: float = 500.0,
    grid: tuple[int, int, int] = (100, 100, 3000),
) -> AnalysisSettings:
    return AnalysisSettings(
        agent, d, "distance", start, desired_dist=dist, x_speed_index=speed_index, checkpoints=grid, dt=0.05
    )


def _fixed(agent: str, d: int, start: int, length: int, grid: tuple[int, int, int], dt: float) -> AnalysisSettings:
    return AnalysisSettings(agent, d, "fixed", start, length=length, checkpoints=grid, dt=dt)


def _table() -> dict[str, AnalysisSettings]:
    rows: list[AnalysisSettings] = []
    # Paper 1 and the half-cheetah dof family: distance 500 (25 m) from step 200 (docs/reference.md, 'Synergy
    # settings table').
    rows += [_dist(a, 6, 8) for a in ("HC", "HCheavy", "HC_Ez", "HC_E1")]
    rows += [_dist(a, 5, 7) for a in ("HC5dof", *(f"HC5dofv{v}" for v in range(2, 7)))]
    rows += [_dist(a, 4, 6) for a in ("HC4dof", *(f"HC4dofv{v}" for v in range(2, 7)))]
    rows += [_dist(a, 3, 5) for a in ("HC3doff", "HC3dofb", "HC3dofv3", "HC3dofv4")]
    rows += [_dist(a, 2, 4) for a in ("HC2dof", *(f"HC2dofv{v}" for v in range(2, 6)))]
    # Other joint subsets of the cheetah (motorsynergy's parametric HC<k>dof): obs = [qpos[1:], qvel], so
    # the root x velocity qvel[0] sits at index k + 2.
    rows += [_dist(f"HC{k}dof", k, k + 2) for k in (1, 3, 6)]
    rows += [_dist("FC", 12, 14)]
    rows += [_dist(a, 12, 14, grid=(100, 100, 1500)) for a in ("FC_sLT", "FC_sLG", "FC_sLGfblr")]
    # Paper 3: the heavy full cheetah at target speeds, 20:20:400.
    rows += [_dist("FCheavy", 12, 14, grid=(20, 20, 400))]
    rows += [_dist("AntRun", 8, 13, start=300, dist=1000.0, grid=(15, 15, 300))]
    rows += [_fixed(a, 8, 250, 550, (20, 20, 500), 0.05) for a in ("AntSquaT", "AntSquaTRedundant")]
    rows += [_fixed(f"HCsquat{k}dof", k, 250, 550, (4, 4, 120), 0.05) for k in (2, 4, 6)]
    # Paper 2: planar arms and 3-D arms, window [300, 700).
    rows += [_fixed("VA", 2, 300, 400, (1, 1, 30), 0.02), _fixed("VA4dof", 4, 300, 400, (1, 1, 30), 0.02)]
    # VA6dof/VA8dof: the reference dict says 13:13:390 but training and collection used 30:30:390
    # (docs/reference.md, 'Synergy settings table').
    rows += [_fixed(f"VA{k}dof", k, 300, 400, (30, 30, 390), 0.02) for k in (6, 8)]
    rows += [_fixed(f"RealArm{k}dof", k, 300, 400, (3, 3, 90), 0.02) for k in range(3, 8)]
    rows += [_fixed("Walker2d", 6, 200, 240, (100, 100, 1000), 0.008)]
    # motorsynergy's own rows: the reference registered these ids but never analysed them (docs/reference.md,
    # 'Synergy settings table'); a fixed window like the Walker2d's, for bodies whose episodes can end early.
    rows += [_fixed(a, 8, 200, 400, (100, 100, 3000), 0.05) for a in ("Ant", "AntHeavy")]
    rows += [_fixed("Humanoid", 17, 200, 400, (100, 100, 3000), 0.015)]
    return {row.agent: row for row in rows}


#: Every agent of the three papers, keyed by the reference abbreviation.
AGENTS: dict[str, AnalysisSettings] = _table()


def known_agents() -> tuple[str, ...]:
    """The keys of :data:`AGENTS`, sorted."""
    return tuple(sorted(AGENTS))


def _resolve(agent: str) -> str | None:
    """Exact key, else the longest key the name extends by a version (``v<digits>``), a ``_``-suffix or, for the
    ``...dof`` agents, any suffix: ``VA4dof_bR`` -> ``VA4dof``, ``FCheavy_sLGv4`` -> ``FCheavy``,
    ``RealArm7dofMinE`` -> ``RealArm7dof``, ``HC5dofv9`` -> ``HC5dof``, ``Walker2d_sL`` -> ``Walker2d``."""
    if agent in AGENTS:
        return agent

    def extends(key: str) -> bool:
        rest = agent[len(key):]
        version = rest.startswith("v") and rest[1:].split("_", 1)[0].isdigit()
        return agent.startswith(key) and (rest.startswith("_") or version or key.endswith("dof"))

    keys = [key for key in AGENTS if extends(key)]
    return max(keys, key=len) if keys else None


def analysis_settings(agent: str, **overrides: Any) -> AnalysisSettings:
    """The settings of ``agent`` (a reference abbreviation), with optional per-experiment overrides.

    Examples
    --------
    >>> s = analysis_settings("HC")
    >>> (s.n_joints, s.window, s.start, s.desired_dist, s.x_speed_index)
    (6, 'distance', 200, 500.0, 8)
    >>> analysis_settings("VA6dof", start=250).start
    250
    """
    key = _resolve(agent)
    if key is None:
        close = difflib.get_close_matches(agent, AGENTS, n=5, cutoff=0.4)
        raise MotorsynergyError(
            f"unknown analysis agent {agent!r}; closest: {close or 'none'}",
            where="analysis_agent",
            fix=f"use one of {list(known_agents())}, or pass explicit AnalysisSettings",
        )
    settings = AGENTS[key]
    if key != agent:
        settings = settings.replace(agent=agent)
    return settings.replace(**overrides) if overrides else settings
