"""``motorsynergy plot KIND RESULTS… [-o FILE]``: one figure of the papers from motorsynergy's tables.

``plot synergies FILE.npz`` draws a file saved by ``synergy --save-synergies`` (W, C, VAF by k).
RESULTS are folders (an experiment, an env or algorithm folder, a run: every run below it, one group
per env id), ``LABEL=FOLDER`` (all runs below FOLDER in one group called LABEL) or a ``.toml``/``.json``
group file. Writes FILE (PNG) and its SVG beside it (or FILE.pdf/.svg and a PNG); ``plot --list``
names every kind. A thin call to :func:`motorsynergy.plots.draw` (docs/figures.md).
"""

from __future__ import annotations

import argparse

from motorsynergy.cli._options import Options, build
from motorsynergy.plots.options import FigureOptions

__all__ = ["DESCRIPTION", "HELP", "OPTIONS", "add_arguments", "handle"]

HELP = "one figure of the papers (learning curves, R² curves, bars, ...)"

#: The flags of :class:`FigureOptions`; each kind receives the ones its function takes.
OPTIONS = Options(FigureOptions)

DESCRIPTION = (
    "Draw one figure type from the tables of runs (synergy.csv, synergy_long.csv, progress.csv, rollouts). "
    "RESULTS: folders (every run below, one group per env id), LABEL=FOLDER (one group called LABEL), or a "
    "group file (.toml/.json with a table 'groups' of label = [folders]). Writes a PNG and an SVG (or PDF). "
    "See docs/figures.md; `plot --list` names every kind."
)


#: The kind that draws a saved synergy file (``synergy --save-synergies``) rather than runs.
SYNERGY_FILE_KIND = "synergies"
_SYNERGY_FILE_LINE = "a saved synergy file (synergy --save-synergies F.npz): W per channel, C over time, VAF by k"


def _plot_synergy_file(args: argparse.Namespace) -> int:
    from pathlib import Path

    from motorsynergy.errors import MotorsynergyError
    from motorsynergy.plots import save_figure
    from motorsynergy.plots.synergy_file import draw_synergy_file
    from motorsynergy.synergy.tool import load_synergies

    if len(args.results) != 1 or Path(args.results[0]).suffix != ".npz":
        raise MotorsynergyError(f"{SYNERGY_FILE_KIND} draws one synergy file; got {args.results or 'none'}",
                                where="RESULTS", fix="e.g. `motorsynergy synergy emg.csv --save-synergies "
                                "emg.npz`, then `motorsynergy plot synergies emg.npz`")
    path = Path(args.results[0])
    figure = build(FigureOptions, OPTIONS.values(args), where="command line")
    fig = draw_synergy_file(load_synergies(path), channel_names=figure.joint_names, title=path.name)
    out = args.output or f"{path.with_suffix('')}.synergies.png"
    for written in save_figure(fig, out, vector=None if figure.png_only else "svg", dpi=figure.dpi):
        print(written)
    return 0


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.plots.kinds import get_kind, list_lines

    if args.list:
        lines = list_lines()
        width = max(len(line.split("  ")[0]) for line in lines)
        print("\n".join([*lines, f"{SYNERGY_FILE_KIND:<{width}}  {_SYNERGY_FILE_LINE}"]))
        return 0
    if args.kind == SYNERGY_FILE_KIND:
        return _plot_synergy_file(args)
    from motorsynergy.errors import MotorsynergyError

    if not args.kind or not args.results:
        raise MotorsynergyError(
            "KIND and RESULTS are needed",
            where="plot",
            fix="e.g. `motorsynergy plot learning-curves results/demo`; `plot --list` names kinds",
        )
    kind = get_kind(args.kind)
    from motorsynergy.plots import draw, figure_notes, groups_from, save_figure
    from motorsynergy.plots.kinds import kind_options

    given = OPTIONS.values(args)
    figure = build(FigureOptions, given, where="command line")
    accepted = kind_options(kind)
    keywords = FigureOptions.keywords
    refused = [f"--{name.replace('_', '-')}" for name in given
               if name in keywords and keywords[name] not in accepted]
    if refused:
        raise MotorsynergyError(f"{kind.name} takes no {', '.join(refused)}", where="plot",
                                fix=f"leave it out; {kind.name} takes {', '.join(accepted) or 'no options'}")
    options = {k: v for k, v in figure.drawing_options().items() if k in accepted}
    groups = groups_from(args.results)
    if kind.takes == "run":
        runs = [r for g in groups for r in g.runs]
        if len(runs) > 1 and args.run is None:
            names = ", ".join(r.label for r in runs[:4]) + (" …" if len(runs) > 4 else "")
            raise MotorsynergyError(
                f"{kind.name} draws one run; RESULTS hold {len(runs)} ({names})",
                where="RESULTS",
                fix="pass one run folder, or choose with --run N (0 = the first)",
            )
        target = runs[args.run or 0] if (args.run or 0) < len(runs) else runs[-1]
        if kind.joint_labels and "joint_names" not in options:
            from motorsynergy.experiments.report import env_joint_names

            names = env_joint_names(target.env_id, target.meta.get("env_kwargs"))
            if names:
                options["joint_names"] = names
    else:
        target = groups
    fig = draw(kind, target, **options)
    out = args.output or f"{kind.name}.png"
    for path in save_figure(fig, out, vector=None if figure.png_only else "svg", dpi=figure.dpi):
        print(path)
    for note in figure_notes(fig):
        print(f"note: {note}")
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("kind", nargs="?", metavar="KIND", help="figure kind (see --list)")
    parser.add_argument("results", nargs="*", metavar="RESULTS", help="folders, LABEL=FOLDER or a group file")
    parser.add_argument("-o", "--output", metavar="FILE", help="output file, .png/.svg/.pdf (default KIND.png)")
    parser.add_argument("--list", action="store_true", help="name every figure kind with one line each")
    parser.add_argument(
        "--run", type=int, default=None, metavar="N", help="which run of RESULTS for one-run figures"
    )
    OPTIONS.add_to(parser, "figure options (each kind takes those its function has)")
