"""The figure kinds: name, what each shows (one line and a caption), which function draws it, and where it
sits on the report page.

A new figure kind is one module (a function ``fn(groups_or_run, **options) -> Figure``) plus one
registration line, :func:`register_kind` (docs/figures.md, 'A new figure kind')::

    register_kind(Kind("my-kind", "my_package.my_figures:my_figure", "groups", "one line", "caption",
                       report_order=95))

Kept free of matplotlib imports so that ``motorsynergy --help`` and ``motorsynergy plot --list``
stay fast; :func:`draw` imports the drawing module only when a figure is made.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from motorsynergy.errors import MotorsynergyError

__all__ = ["KINDS", "Kind", "draw", "get_kind", "kind_options", "register_kind", "report_kinds", "unregister_kind"]


@dataclass(frozen=True)
class Kind:
    """One figure type."""

    name: str
    function: str
    """``module:function``: a module of ``motorsynergy.plots`` (``"summary:synergy_bars"``) or any importable
    module by its name (``"my_figures:final_p"``)."""
    takes: str
    """``"groups"`` (any number of runs, grouped) or ``"run"`` (one run, one checkpoint)."""
    summary: str
    """One line for ``plot --list``."""
    caption: str
    """What the figure shows, for the report; says where it differs from the papers' figure."""
    report_order: int | None = None
    """Position on the report page among the kinds that take the same target (ascending); ``None``: the report
    leaves it out (``plot`` still draws it)."""
    needs: str = ""
    """What a run must have on disk beyond synergy.csv: ``"progress"`` (progress.csv), ``"rollouts"``
    (rollouts/<epoch>.npz) or ``""``; the report draws the kind from the runs that have it."""
    joint_labels: bool = False
    """Whether the figure labels joints (the report passes the env's joint names)."""
    defaults: Mapping[str, Any] = field(default_factory=dict)
    """Options passed to :attr:`function` unless the caller gives them (``p-vs-asa``: ``swap=True``)."""


#: Every figure kind: the built-in ones, then those added by :func:`register_kind`.
KINDS: list[Kind] = [
    Kind(
        "r2-curves",
        "development:r2_curves",
        "run",
        "R² vs number of synergies for every checkpoint, overlaid (spatiotemporal, spatial)",
        "R² against the number of synergies k at every checkpoint of one run, colour = environment steps "
        "(yellow early, dark late). These are the curves whose areas are in synergy.csv (the analysis "
        "window and the papers' unsquared spatiotemporal R²); the papers' development figure used a fixed "
        "28-step window and the squared R² (VAF), which `--definition vaf` shows.",
        report_order=10,
    ),
    Kind(
        "development",
        "development:synergy_development",
        "groups",
        "SA with P and PI over training, three y axes, mean ± std over seeds",
        "Spatiotemporal synergy area SA (left axis), performance P and performance-energy PI = P/E (right "
        "axes) at each checkpoint, mean ± std over seeds. The papers' version plotted a weighted area and "
        "renumbered checkpoints after removing outliers; this one plots synergy.csv's SA against "
        "environment steps, every checkpoint kept.",
        report_order=20,
    ),
    Kind(
        "learning-curves",
        "development:learning_curves",
        "groups",
        "SA, P, PI and P×PI over training, one line per group, mean ± std",
        "SA, P, PI and P×PI = 0.6 P/max|P| + 0.4 PI/max|PI| (per run over its checkpoints) against "
        "environment steps, one line per group and algorithm, mean ± std over seeds. The papers divided by "
        "max P (not max |P|) and replaced divergent PI points; here every checkpoint is drawn as analysed.",
        report_order=30,
    ),
    Kind(
        "stopping",
        "development:stopping_curves",
        "groups",
        "FSA, DSA, ASA if training had stopped at each checkpoint",
        "The summary metrics had training been stopped at each checkpoint c: FSA_c = SA_c, DSA_c = SA_c − "
        "SA_1, ASA_c = max − min of SA_1..SA_c, mean ± std over seeds.",
        report_order=50,
    ),
    Kind(
        "similarity",
        "similarity:similarity_over_training",
        "groups",
        "synergy similarity of each checkpoint to the final one, and seed to seed",
        "Matched similarity (mean |cosine| after Hungarian matching, docs/synergy.md) of each checkpoint's "
        "k spatial synergies to the same run's final ones against environment steps, mean ± std over "
        "seeds; dashed: the shuffled baseline (chance), shaded up to its 95th percentile. Where a series "
        "has two or more seeds, the right panel is the similarity of the final synergies of every pair of "
        "seeds (dots), mean ± std, against the baseline's 95th percentile (dashed). The numbers of "
        "`motorsynergy similarity` (PCA of the first 10 rollout episodes of each checkpoint, k = smallest "
        "with VAF >= 0.9 at the first seed's final checkpoint); no paper has this figure.",
        report_order=60, needs="rollouts",
    ),
    Kind(
        "energy",
        "development:energy_curves",
        "groups",
        "performance, energy and performance-energy over training (EMBC)",
        "Performance P, energy E and performance-energy P/E over training, mean ± std over seeds: from "
        "each epoch's evaluation episodes (progress.csv) when recorded, else from each checkpoint's "
        "deterministic rollouts. The EMBC paper's script plotted a spring-energy difference per epoch; "
        "motorsynergy's tables hold E (the papers' energy proxy), which is drawn instead.",
        report_order=40,
    ),
    Kind(
        "returns",
        "development:returns_curves",
        "groups",
        "training (and evaluation) return per epoch from progress.csv",
        "The learning curve: mean return of the training episodes of each epoch (and of the evaluation "
        "episodes, when recorded) against environment steps, mean ± std over seeds.",
        report_order=10, needs="progress",
    ),
    Kind(
        "synergy-bars",
        "summary:synergy_bars",
        "groups",
        "FSA, DSA, ASA bars per group, algorithms side by side",
        "Final synergy area FSA, its development DSA = final − first and its range ASA = max − min over "
        "checkpoints, per group, one bar per algorithm, mean ± std over seeds.",
        report_order=70,
    ),
    Kind(
        "performance-bars",
        "summary:performance_bars",
        "groups",
        "FP, FPI, FE bars per group, algorithms side by side",
        "Final performance FP, performance-energy FPI = FP/FE and energy FE, per group, one bar per "
        "algorithm, mean ± std over seeds. The papers used the pure FPP where a task has a pure term; "
        "`--pure` draws FPP and FPPI.",
        report_order=80,
    ),
    Kind(
        "asa-vs-p",
        "summary:asa_vs_performance",
        "groups",
        "ASA against FP, FPI and FE, one point per group",
        "Synergy range ASA against final performance FP, performance-energy FPI and energy FE, one point "
        "per group (labelled) joined in group order per algorithm, ± std of ASA over seeds.",
        report_order=90,
    ),
    Kind(
        "p-vs-asa",
        "summary:asa_vs_performance",
        "groups",
        "FP, FPI (y) against ASA (x): the same data, axes swapped",
        "Final performance FP and performance-energy FPI with ± std over seeds against the synergy range "
        "ASA (and FE against ASA), one point per group joined in group order per algorithm.",
        report_order=100, defaults={"swap": True},
    ),
    Kind(
        "spatial-components",
        "components:spatial_components",
        "run",
        "spatial synergies W: joint loadings of the first components",
        "The first spatial synergies W_k of the last checkpoint (unit-norm joint loadings) and the share "
        "of variance each adds.",
        report_order=20, joint_labels=True,
    ),
    Kind(
        "spatiotemporal-components",
        "components:spatiotemporal_components",
        "run",
        "spatiotemporal synergies W: per-joint waveforms of the first components",
        "The first spatiotemporal synergies of the last checkpoint: column k is W_k, row d its waveform for "
        "joint d over the (phase-aligned) analysis window; unit norm over all joints and steps.",
        report_order=30, joint_labels=True,
    ),
    Kind(
        "activations",
        "components:activations",
        "run",
        "activations C: per-episode amplitudes and spatial C(t)",
        "Activations of the last checkpoint: each episode's amplitude of the first spatiotemporal synergies "
        "(left) and the spatial activations C_k(t) of the first episode over the window (right).",
        report_order=40,
    ),
    Kind(
        "reconstruction",
        "components:reconstruction",
        "run",
        "original vs reconstructed actions per joint (rank 3 spatiotemporal)",
        "Centred actions of the last checkpoint over the analysis window (black) and their rank-3 "
        "spatiotemporal reconstruction (dashed), mean ± std over episodes, per joint.",
        report_order=50, joint_labels=True,
    ),
]


_BUILT_IN = tuple(KINDS)


def get_kind(name: str) -> Kind:
    """The kind called ``name``; an unknown name lists the known ones."""
    for kind in KINDS:
        if kind.name == name:
            return kind
    import difflib

    close = difflib.get_close_matches(name, [k.name for k in KINDS], n=3)
    raise MotorsynergyError(
        f"unknown figure kind {name!r}" + (f" (did you mean {', '.join(close)}?)" if close else ""),
        where="KIND",
        fix="`motorsynergy plot --list` names every kind",
    )


def draw(kind: str | Kind, target: Any, **options: Any) -> Any:
    """Draw figure ``kind`` of ``target`` (a list of groups, or one run) and return the Figure."""
    kind = get_kind(kind) if isinstance(kind, str) else kind
    return _function(kind)(target, **{**kind.defaults, **options})


def _function(kind: Kind) -> Any:
    import importlib.util

    module, function = kind.function.split(":")
    own = f"motorsynergy.plots.{module}"
    path = own if "." not in module and importlib.util.find_spec(own) is not None else module
    return getattr(importlib.import_module(path), function)


def kind_options(kind: str | Kind) -> tuple[str, ...]:
    """The keyword options the kind's function takes (besides its target), read from its signature: the
    options ``plot`` passes to it (imports the drawing module)."""
    import inspect

    kind = get_kind(kind) if isinstance(kind, str) else kind
    parameters = list(inspect.signature(_function(kind)).parameters.values())[1:]
    return tuple(p.name for p in parameters if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)
                 and p.name not in kind.defaults)


def register_kind(kind: Kind) -> Kind:
    """Add a figure kind (``plot``, plan groups and, with a ``report_order``, the report draw it); a name twice
    is an error."""
    if kind.takes not in ("groups", "run"):
        raise MotorsynergyError(f"figure kind {kind.name!r}: takes must be 'groups' or 'run', got {kind.takes!r}",
                                where="register_kind", fix="takes='groups' (runs grouped) or 'run' (one run)")
    if ":" not in kind.function:
        raise MotorsynergyError(f"figure kind {kind.name!r}: function {kind.function!r} is not 'module:function'",
                                where="register_kind", fix="e.g. function='my_package.figures:my_figure'")
    if any(k.name == kind.name for k in KINDS):
        raise MotorsynergyError(f"figure kind {kind.name!r} is already registered", where="register_kind",
                                fix="pick another name")
    KINDS.append(kind)
    return kind


def unregister_kind(name: str) -> None:
    """Remove a kind added by :func:`register_kind` (the built-in kinds stay)."""
    KINDS[:] = [k for k in KINDS if k.name != name or k in _BUILT_IN]


def report_kinds(takes: str) -> list[Kind]:
    """The kinds the report draws for ``takes`` (``"groups"`` or ``"run"``), in page order."""
    return sorted((k for k in KINDS if k.takes == takes and k.report_order is not None),
                  key=lambda k: k.report_order)


def list_lines(kinds: Sequence[Kind] | None = None) -> list[str]:
    """``name  one-line summary`` for each kind (default: all), aligned."""
    kinds = KINDS if kinds is None else kinds
    width = max(len(k.name) for k in kinds)
    return [f"{k.name:<{width}}  {k.summary}" for k in kinds]
