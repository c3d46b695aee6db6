"""``motorsynergy envs``: list the registered environments (or describe one)."""

from __future__ import annotations

import argparse

from motorsynergy.cli._agents import add_agent_flags, env_overrides

__all__ = ["DESCRIPTION", "HELP", "add_arguments", "handle"]

HELP = "list environment ids with body, dof, observation/action sizes and task"
DESCRIPTION = "List every registered environment id, or describe one with its joint table."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("ids", nargs="*", metavar="PATTERN",
                        help="ids to list: part of an id (Ant, squat; any case) or a glob ('*Squat*-v0'); "
                             "default: all")
    parser.add_argument("--paper", choices=["P1", "P2", "P3"], help="only the ids this paper used")
    parser.add_argument("--describe", metavar="ID", help="print the parameters and joint table of one id")
    add_agent_flags(parser)


def handle(args: argparse.Namespace) -> int:
    from motorsynergy.errors import MotorsynergyError
    from motorsynergy.tasks import env_ids
    from motorsynergy.tasks.catalog import describe, env_table, filter_ids

    if args.set and not args.describe:
        raise MotorsynergyError("--set changes the parameters of the id that --describe prints; nothing to change "
                                "in a list", where="--set", fix="add --describe ID, e.g. --describe HalfCheetah "
                                "--set mass_scale=2")
    overrides = env_overrides(args)
    if args.describe:
        try:
            text = describe(args.describe, **overrides)
        except MotorsynergyError:
            raise
        except (TypeError, ValueError) as exc:
            raise MotorsynergyError(f"{args.describe} rejects the overrides {overrides} ({exc})", where="--set",
                                    fix="give numbers as numbers, e.g. --set energy_weight=0.5") from exc
        print(text)
        return 0
    ids = filter_ids(args.ids, env_ids(args.paper))
    rows = env_table(ids)
    cols = ("id", "body", "dof", "obs", "act", "task", "energy_weight", "agent", "paper")
    widths = {c: max(len(c), *(len(str(r[c])) for r in rows)) for c in cols}
    print("  ".join(c.ljust(widths[c]) for c in cols))
    for row in rows:
        print("  ".join(str(row[c]).ljust(widths[c]) for c in cols))
    return 0
