"""The report page being built: its body, the figures and tables on it and what is missing (:class:`Page`)."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError
from motorsynergy.plots.kinds import Kind
from motorsynergy.report import html

__all__ = ["Page", "ReportResult"]


@dataclass
class ReportResult:
    """What :func:`write_report` wrote."""

    path: Path
    figures: list[str] = field(default_factory=list)
    """Ids of the figures on the page (``<kind>`` or ``<kind>--<run label>``)."""
    tables: list[str] = field(default_factory=list)
    """Ids of the tables on the page."""
    missing: list[str] = field(default_factory=list)
    """Sentences of the "what is missing" section."""
    seconds: float = 0.0


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in text).strip("-")


class Page:
    """Collects the body of the page and the ids of what it holds."""

    def __init__(self, root: Path, figures_dir: Path, formats: Sequence[str]) -> None:
        self.root, self.figures_dir, self.formats = root, figures_dir, tuple(formats)
        self.body: list[str] = []
        self.result = ReportResult(root / "report.html")

    def missing(self, text: str) -> None:
        if text not in self.result.missing:
            self.result.missing.append(text)

    def add_figure(self, kind: Kind, make: Callable[[], Any], *, suffix: str = "", title: str = "") -> None:
        from motorsynergy.plots.notes import figure_notes
        from motorsynergy.plots.style import write_formats

        ident = kind.name + (f"--{_slug(suffix)}" if suffix else "")
        try:
            fig = make()
        except MotorsynergyError as exc:
            self.missing(f"Figure {ident} not drawn: {exc}")
            return
        paths = write_formats(fig, self.figures_dir / ident, self.formats, dpi=150)
        embedded = paths[0]  # the first format is the one embedded
        mime = "image/svg+xml" if embedded.suffix == ".svg" else f"image/{embedded.suffix[1:]}"
        links = {p.suffix[1:].upper(): os.path.relpath(p, self.root) for p in paths}
        heading = f"<h3>{html.esc(title or kind.summary)}</h3>"
        self.body.append(
            heading
            + html.figure(
                embedded.read_bytes(),
                mime=mime,
                alt=f"{kind.name} {suffix}",
                caption=kind.caption,
                notes=figure_notes(fig),
                links=links,
                ident=ident,
            )
        )
        self.result.figures.append(ident)
        fig.clear()

    def add_table(self, ident: str, header: Sequence[str], rows: Sequence[Sequence[Any]], caption: str) -> None:
        self.body.append(html.table(header, rows, caption=caption, ident=ident))
        self.result.tables.append(ident)
