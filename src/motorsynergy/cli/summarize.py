"""``motorsynergy summarize EXPERIMENT``: per-run and across-run synergy summaries (docs/reference.md, 'Trial and
summary statistics')."""

from __future__ import annotations

import argparse

__all__ = ["DESCRIPTION", "HELP", "add_arguments", "handle"]

HELP = "FSA/DSA/ASA and correlations per run and across runs, split by algorithm"
DESCRIPTION = (
    "Read every <run>/synergy.csv of an experiment and write summary/<env-id>/"
    "{process_all_surface,final_summary}.csv, summary.csv and summary_long.csv."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("experiment", help="experiment folder (results/<experiment>)")
    parser.add_argument("--no-div", action="store_true", help="summarise the synergy_no_div.csv tables")


def handle(args: argparse.Namespace) -> int:
    import sys
    import warnings
    from pathlib import Path

    from motorsynergy.errors import MotorsynergyError
    from motorsynergy.fileio import folder_lock
    from motorsynergy.synergy.summary import summarize_experiment

    if not Path(args.experiment).is_dir():
        raise MotorsynergyError("folder not found", where=args.experiment, fix="pass an experiment folder")
    with folder_lock(args.experiment, what=f"experiment {args.experiment}"), \
            warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        path = summarize_experiment(args.experiment, no_div=args.no_div)
    for warning in caught:
        print(f"motorsynergy summarize: note: {warning.message}", file=sys.stderr)
    print(path)
    return 0
