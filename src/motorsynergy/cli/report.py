"""``motorsynergy report EXPERIMENT``: ``report.html``: every figure, the metric tables, each run's provenance.

A thin call to :func:`motorsynergy.report.write_report`; prints the path of the page. Works on an
incomplete experiment too: the page says what is missing and which command makes it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from motorsynergy.errors import MotorsynergyError

__all__ = ["DESCRIPTION", "HELP", "add_arguments", "handle"]

HELP = "report.html of an experiment: figures, tables, provenance"

DESCRIPTION = (
    "Write EXPERIMENT/report.html: every figure (also saved under EXPERIMENT/figures/, SVG by default), the "
    "metric tables, videos of the last checkpoint where made, and each run's configuration, versions and "
    "provenance. Self-contained: opens offline. An incomplete experiment gives a page that says what is missing."
)


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.experiments.report import env_joint_names
    from motorsynergy.fileio import folder_lock
    from motorsynergy.report import write_report

    if not Path(args.experiment).is_dir():
        raise MotorsynergyError(f"no experiment folder {args.experiment}", where="motorsynergy report EXPERIMENT",
                                fix="pass a folder made by motorsynergy run (e.g. results/demo)")
    with folder_lock(args.experiment, what=f"experiment {args.experiment}"):  # not while a pipeline writes it
        result = write_report(
            args.experiment, out=args.output, formats=args.formats, kinds=args.only, joint_names=env_joint_names
        )
    for line in result.missing:
        print(f"missing: {line}")
    print(result.path)
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("experiment", help="experiment folder (results/<experiment>)")
    parser.add_argument(
        "-o", "--output", metavar="FILE", default=None, help="page to write (default EXPERIMENT/report.html)"
    )
    parser.add_argument(
        "--formats",
        nargs="+",
        choices=("svg", "png", "pdf"),
        default=["svg"],
        help="files per figure under figures/; the first of svg/png is embedded (default svg)",
    )
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="KIND",
        default=None,
        help="draw only these figure kinds (default: all; `plot --list` names them)",
    )
