"""The subcommand contract of ``motorsynergy.cli``: one module per command, nothing to register."""

from __future__ import annotations

import argparse
import importlib
import pkgutil

import pytest

import motorsynergy.cli as cli

COMMAND_MODULES = sorted(m.name for m in pkgutil.iter_modules(cli.__path__) if not m.name.startswith("_"))


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


@pytest.mark.parametrize("name", COMMAND_MODULES)
def test_every_command_module_defines_the_contract(name):
    module = importlib.import_module(f"motorsynergy.cli.{name}")
    assert isinstance(module.HELP, str) and module.HELP.strip()
    assert isinstance(module.DESCRIPTION, str) and module.DESCRIPTION.strip()
    assert callable(module.add_arguments) and callable(module.handle)
    for optional in ("USAGE", "RAW_DESCRIPTION"):
        assert optional in module.__all__ or not hasattr(module, optional)


def test_the_commands_are_the_modules_named_with_dashes():
    commands = _subcommands(cli.build_parser())
    assert sorted(commands) == sorted(n.replace("_", "-") for n in COMMAND_MODULES)
    assert "import-legacy" in commands
    for name, parser in commands.items():
        module = importlib.import_module(f"motorsynergy.cli.{name.replace('-', '_')}")
        assert parser.description == module.DESCRIPTION
        assert parser.get_default("func") is module.handle
        raw = getattr(module, "RAW_DESCRIPTION", False)
        assert (parser.formatter_class is argparse.RawDescriptionHelpFormatter) == raw


def test_only_the_command_that_runs_builds_its_flags():
    commands = _subcommands(cli.build_parser("summarize"))
    flags = {name: {s for a in p._actions for s in a.option_strings} for name, p in commands.items()}
    assert "--no-div" in flags["summarize"]
    assert flags["train"] == {"-h", "--help"}  # only argparse's own
    assert "--epochs" in {s for a in _subcommands(cli.build_parser("train"))["train"]._actions
                          for s in a.option_strings}
