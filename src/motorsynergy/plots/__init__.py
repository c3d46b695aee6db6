"""Every figure type of the papers, one function each: tables in, a matplotlib ``Figure`` out.

Figures read motorsynergy's own tables (``synergy.csv``, ``synergy_long.csv``, ``progress.csv``,
``rollouts/<epoch>.npz``) through :mod:`motorsynergy.plots.data`; groups of runs come from folders,
``LABEL=FOLDER`` arguments or a group file, never from code. ``docs/figures.md`` lists each figure
and what it shows; ``motorsynergy plot --list`` names them.

Importing this package imports neither numpy nor matplotlib; the drawing modules do::

    from motorsynergy.plots import groups_from, draw, save_figure
    fig = draw("learning-curves", groups_from(["results/demo"]))
    save_figure(fig, "learning.png")            # learning.png + learning.svg
"""

from __future__ import annotations

from typing import Any

from motorsynergy._lazy import lazy_attributes

__all__ = [
    "KINDS",
    "Group",
    "Kind",
    "Run",
    "Series",
    "draw",
    "figure_notes",
    "find_run_dirs",
    "get_kind",
    "groups_from",
    "read_group_file",
    "read_table",
    "save_figure",
]


_LAZY = {
    "Group": "data",
    "Run": "data",
    "Series": "data",
    "find_run_dirs": "data",
    "groups_from": "data",
    "read_group_file": "data",
    "read_table": "data",
    "KINDS": "kinds",
    "Kind": "kinds",
    "draw": "kinds",
    "get_kind": "kinds",
}


__getattr__ = lazy_attributes(__name__, _LAZY)


def save_figure(fig: Any, path: Any, **options: Any) -> Any:
    """:func:`motorsynergy.plots.style.save_figure` (PNG plus SVG or PDF), imported on first use."""
    from motorsynergy.plots.style import save_figure as save

    return save(fig, path, **options)


def figure_notes(fig: Any) -> list[str]:
    """What a figure function noted as missing or different (:func:`motorsynergy.plots.notes.figure_notes`)."""
    from motorsynergy.plots.notes import figure_notes as notes

    return notes(fig)
