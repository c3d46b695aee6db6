"""The flags of the commands that build one env by id (``envs --describe``, ``show``): parameter overrides and
a file of user agents to register first."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_agent_flags", "env_overrides"]


def add_agent_flags(parser: argparse.ArgumentParser) -> None:
    """``--set KEY=VALUE`` (repeatable) and ``--agents FILE``."""
    parser.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a parameter (JSON value)")
    parser.add_argument("--agents", metavar="FILE", help="JSON file of user agents to register first")


def env_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """Register ``--agents`` (if given) and return the ``--set`` overrides as a dict."""
    from motorsynergy.tasks import load_agents, parse_overrides

    if args.agents:
        load_agents(args.agents)
    return parse_overrides(args.set)
