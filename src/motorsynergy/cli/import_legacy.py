"""``motorsynergy import-legacy FOLDER --out RESULTS``: the reference system's collected data -> run folders."""

from __future__ import annotations

import argparse

__all__ = ["DESCRIPTION", "HELP", "add_arguments", "handle"]

HELP = "import the reference trajectory_npy data as motorsynergy runs"
DESCRIPTION = (
    "Read trajectory_npy/{actions_npy,states_npy,reward_energy_dict,pure_reward_dict}/<name>.npy "
    "(reward dictionaries through a restricted unpickler) and write one run folder per agent and trial."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", help="the reference trajectory_npy folder (or a folder above it)")
    parser.add_argument("--out", required=True, help="results folder")
    parser.add_argument("--experiment", default="legacy", help="experiment name (default: legacy)")
    parser.add_argument("--force", action="store_true", help="replace run folders an earlier import wrote")


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.synergy.legacy import import_legacy

    runs = import_legacy(args.folder, args.out, args.experiment, force=args.force)
    for run in runs:
        print(run)
    print(f"imported {len(runs)} run(s) into {args.out}/{args.experiment}")
    return 0
