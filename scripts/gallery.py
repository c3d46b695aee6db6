"""Redraw the figure gallery of docs/gallery.md: every figure kind, from one experiment's results.

    .venv/bin/python scripts/gallery.py results/demo            # after `make demo`
    .venv/bin/python scripts/gallery.py results/demo --out docs/gallery

Each kind is drawn with :func:`motorsynergy.plots.draw` exactly as ``motorsynergy plot`` draws it (the group
kinds from every run of the experiment, the one-run kinds from its first run, last checkpoint), saved as a
small PNG (dpi 80) under ``--out``, and listed in ``docs/gallery.md`` with its caption and any note the
figure carries.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib.pyplot as plt

from motorsynergy.plots import draw, figure_notes, groups_from, save_figure
from motorsynergy.plots.kinds import KINDS

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("experiment", type=Path)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "gallery")
    parser.add_argument("--page", type=Path, default=ROOT / "docs" / "gallery.md")
    parser.add_argument("--dpi", type=int, default=80)
    args = parser.parse_args(argv)
    groups = groups_from([args.experiment])
    first = groups[0].runs[0]
    args.out.mkdir(parents=True, exist_ok=True)
    lines = ["# Figure gallery", "",
             f"Every figure kind, drawn from `{args.experiment.as_posix()}` (`make demo`) by "
             "`scripts/gallery.py`; `motorsynergy plot KIND RESULTS` draws any of them from any results "
             "(docs/figures.md). One-run kinds show the first run, last checkpoint.", ""]
    for kind in KINDS:
        fig = draw(kind, first if kind.takes == "run" else groups)
        path = args.out / f"{kind.name}.png"
        save_figure(fig, path, vector=None, dpi=args.dpi)
        notes = figure_notes(fig)
        plt.close(fig)
        rel = path.relative_to(args.page.parent) if path.is_relative_to(args.page.parent) else path
        lines += [f"## {kind.name}", "", kind.caption, "", f"![{kind.summary}]({rel.as_posix()})", ""]
        lines += [f"*Note on this figure: {note}*" for note in notes] + ([""] if notes else [])
        print(path, flush=True)
    # the one kind drawn from a file rather than runs: a saved synergy file of the first run's last rollouts
    import tempfile

    from motorsynergy.plots.synergy_file import draw_synergy_file
    from motorsynergy.synergy.tool import load_synergies, synergy_of_file

    rollout = sorted((first.path / "rollouts").glob("*.npz"))[-1]
    with tempfile.TemporaryDirectory() as tmp:
        saved = Path(tmp) / "synergies.npz"
        synergy_of_file(rollout, "spatial", out=Path(tmp) / "table.csv", save=saved)
        fig = draw_synergy_file(load_synergies(saved), title=f"{first.label}: {rollout.name}, spatial PCA")
    path = args.out / "synergies.png"
    save_figure(fig, path, vector=None, dpi=args.dpi)
    plt.close(fig)
    rel = path.relative_to(args.page.parent) if path.is_relative_to(args.page.parent) else path
    lines += ["## synergies (a saved synergy file)", "",
              "`motorsynergy synergy FILE --save-synergies F.npz`, then `motorsynergy plot synergies F.npz`: "
              "W per channel, C over time (mean ± sd over episodes), VAF by number of synergies with the chosen k "
              "(docs/synergy.md, section 17). Here: the first run's last rollouts.", "",
              f"![a saved synergy file]({rel.as_posix()})", ""]
    print(path, flush=True)
    args.page.write_text("\n".join(lines))
    print(args.page)
    return 0


if __name__ == "__main__":
    sys.exit(main())
