"""``motorsynergy analyze RUN|EXPERIMENT``: synergy.csv per run (the reference *_all_surface.csv)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from motorsynergy.cli._options import Options
from motorsynergy.synergy.settings import AnalysisSettings

__all__ = ["DESCRIPTION", "HELP", "OPTIONS", "add_arguments", "handle"]

HELP = "spatial and spatiotemporal synergy of every checkpoint of a run or experiment"
DESCRIPTION = (
    "Write <run>/synergy.csv (columns Checkpoint, Surface Area, P, PI, E, PP, PPI, Spatial area; "
    "rows from the final checkpoint to the first) and <run>/synergy_long.csv. Settings come from "
    "run.json's analysis_agent; the options below override them."
)

#: One flag per field of :class:`AnalysisSettings` (each overrides the agent's row); ``--agent`` picks the row.
OPTIONS = Options(AnalysisSettings, skip={"agent"})


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", help="a run folder (with run.json) or an experiment folder")
    parser.add_argument(
        "--no-div", action="store_true",
        help="remove divergent checkpoints (docs/reference.md, 'Divergence removal')",
    )
    parser.add_argument("--agent", default=None, help="settings of this agent instead of run.json's")
    OPTIONS.add_to(parser, "analysis settings (override the agent's; a --length alone switches to a fixed "
                           "window)")


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.errors import MotorsynergyError
    from motorsynergy.synergy.analysis import analyze_experiment, analyze_run
    from motorsynergy.synergy.settings import analysis_settings

    overrides: dict[str, Any] = OPTIONS.values(args)
    if "length" in overrides and "window" not in overrides:
        overrides["window"] = "fixed"
    settings = analysis_settings(args.agent) if args.agent else None
    kwargs: dict[str, Any] = {
        "no_div": args.no_div,
        "overrides": overrides or None,
    }
    from motorsynergy.experiments.analyze import one_line_warnings
    from motorsynergy.fileio import folder_lock

    if not Path(args.path).is_dir():
        raise MotorsynergyError("folder not found", where=args.path, fix="pass a run or experiment folder")
    paths: list[Path] = []
    with folder_lock(args.path, what=f"folder {args.path}"), one_line_warnings(  # no other command writes it
            lambda line: print(f"motorsynergy analyze: warning: {line}", file=sys.stderr), str(args.path),
            lambda: paths):
        if (Path(args.path) / "run.json").is_file():
            paths += [analyze_run(args.path, settings, **kwargs)]
        else:
            paths += analyze_experiment(args.path, settings, **kwargs)
    for path in paths:
        print(path)
    return 0
