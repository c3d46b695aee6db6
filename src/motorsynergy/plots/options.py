"""The options of ``motorsynergy plot`` as data (a light module: no matplotlib), so that the command generates
its flags from them; a figure kind receives the options its function takes (:func:`kinds.kind_options`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

__all__ = ["FigureOptions"]


@dataclass(frozen=True)
class FigureOptions:
    """How one figure is drawn and written (docs/figures.md)."""

    #: Field -> the figure functions' keyword it sets (``pure`` is ``performance="PP"``); the other fields
    #: (``dpi``, ``png_only``) are about the file, not the drawing.
    keywords: ClassVar[dict[str, str]] = {"epoch": "epoch", "definition": "definition", "pure": "performance",
                                          "joint_names": "joint_names", "metrics": "metrics"}

    epoch: int | None = None
    """checkpoint of one-run figures; None: the last."""
    definition: Literal["reference", "vaf"] = "reference"
    """R² of r2-curves: the papers' numbers (reference) or the standard VAF."""
    pure: bool = False
    """pure performance PP, PPI instead of P, PI (development, performance-bars, asa-vs-p, p-vs-asa)."""
    joint_names: tuple[str, ...] | None = None
    """joint labels of one-run figures (the channel names of a synergy file); None: the env's joint names."""
    metrics: tuple[str, ...] | None = None
    """learning-curves panels; None: SA P PI PxPI (also 'Spatial area', E, PP, PPI)."""
    dpi: int = 200
    """PNG resolution."""
    png_only: bool = False
    """write the PNG only (no SVG)."""

    def drawing_options(self) -> dict[str, object]:
        """The figure functions' keywords these options stand for (``pure`` is ``performance="PP"``)."""
        out: dict[str, object] = {"epoch": self.epoch, "definition": self.definition}
        if self.pure:
            out["performance"] = "PP"
        if self.joint_names:
            out["joint_names"] = list(self.joint_names)
        if self.metrics:
            out["metrics"] = tuple(self.metrics)
        return out
