"""The ``motorsynergy`` command: one subcommand per pipeline stage.

Each subcommand lives in its own module in this package, named after it (``import_legacy.py``
is ``motorsynergy import-legacy``), and defines::

    HELP: str                 # its line in ``motorsynergy --help``
    DESCRIPTION: str          # the text of ``motorsynergy COMMAND --help``
    def add_arguments(parser: argparse.ArgumentParser) -> None
    def handle(args: argparse.Namespace) -> int   # the exit status

and optionally ``USAGE`` (a usage line) and ``RAW_DESCRIPTION = True`` (keep the description's line
breaks). Modules are discovered automatically (``pkgutil``), so adding a subcommand means adding one
file, with no central list to edit; :func:`build_parser` makes the parser the same way for all of them.
A subcommand stays a thin call to a public library function; errors of type
:class:`~motorsynergy.errors.MotorsynergyError` print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence
from types import ModuleType

from motorsynergy.errors import MotorsynergyError
from motorsynergy.threads import prefer_single_threaded_blas

__all__ = ["build_parser", "main"]


class _Version(argparse.Action):
    """``--version``, reading the version only when asked (see ``motorsynergy.__getattr__``)."""

    def __call__(self, parser: argparse.ArgumentParser, *args: object, **kwargs: object) -> None:
        import motorsynergy

        print(f"motorsynergy {motorsynergy.__version__}")  # on stdout, as argparse's own version action
        parser.exit(0)


#: While :func:`build_parser` runs for one command line: the subcommand it names ("" for none);
#: ``None`` builds every subcommand's flags. See :func:`wants_flags`.
_BUILDING_FOR: str | None = None


def wants_flags(command: str) -> bool:
    """Whether ``command``'s flags (``add_arguments``) should be built now.

    ``motorsynergy --help`` and any other subcommand need only its name and help line, so a
    command's flags (many of them generated from the configs, for ``train`` and ``run``) are built
    only when that command is the one run.
    """
    return _BUILDING_FOR is None or _BUILDING_FOR == command


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Build the top-level parser with every subcommand module of this package.

    ``command``: the subcommand about to run; the others skip their generated flags (faster help).
    ``None`` (the default) builds everything.
    """
    global _BUILDING_FOR
    _BUILDING_FOR = command
    try:
        return _build_parser()
    finally:
        _BUILDING_FOR = None


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="motorsynergy",
        description="Train RL agents on MuJoCo bodies and measure how their motor synergies develop.",
    )
    parser.add_argument("--version", action=_Version, nargs=0, help="show the version and exit")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            _add_command(subparsers, importlib.import_module(f"{__name__}.{info.name}"))
    return parser


def _add_command(subparsers: argparse._SubParsersAction, module: ModuleType) -> None:
    """The subcommand of one module (see the package's docstring for what the module defines)."""
    name = module.__name__.rsplit(".", 1)[1].replace("_", "-")
    raw = getattr(module, "RAW_DESCRIPTION", False)
    parser = subparsers.add_parser(
        name, help=module.HELP, description=module.DESCRIPTION, usage=getattr(module, "USAGE", None),
        formatter_class=argparse.RawDescriptionHelpFormatter if raw else argparse.HelpFormatter)
    parser.set_defaults(func=module.handle)
    if wants_flags(name):
        module.add_arguments(parser)


def _did_you_mean(parser: argparse.ArgumentParser, argv: Sequence[str]) -> None:
    """Exit with a suggestion when the first word is a mistyped subcommand (``motorsynergy trian``)."""
    import difflib

    first = next((a for a in argv if not a.startswith("-")), None)
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if first is None or not actions or first in actions[0].choices:
        return
    close = difflib.get_close_matches(first, list(actions[0].choices), n=3, cutoff=0.5)
    hint = f"; did you mean {' or '.join(close)}?" if close else ""
    parser.exit(2, f"motorsynergy: error: unknown command {first!r}{hint} "
                   f"(commands: {', '.join(sorted(actions[0].choices))})\n")


#: MUJOCO_GL values MuJoCo accepts (others make ``import mujoco``'s renderer raise), by platform.
_MUJOCO_GL = {"Linux": ("glx", "egl", "osmesa"), "Windows": ("wgl",), "Darwin": ("cgl",)}
_MUJOCO_GL_ANY = ("", "enable", "enabled", "on", "true", "1", "glfw", "disable", "disabled", "off", "false", "0")


#: Commands that compile JAX programs (they keep them in the persistent cache).
_COMPILING_COMMANDS = ("train", "run", "demo", "collect", "play")


def check_environment() -> None:
    """Refuse environment variables that would make a dependency fail later with a traceback."""
    import os
    import platform

    value = os.environ.get("MUJOCO_GL", "").lower().strip()
    valid = _MUJOCO_GL_ANY + _MUJOCO_GL.get(platform.system(), ())
    if value not in valid:
        raise MotorsynergyError(
            f"MUJOCO_GL={value!r} is not a MuJoCo rendering backend",
            where="environment variable MUJOCO_GL",
            fix=f"use one of {', '.join(v for v in valid if v)} (egl renders without a display), or unset it",
        )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the process exit status."""
    prefer_single_threaded_blas()  # before any subcommand imports numpy: results repeat bit for bit
    argv_given = argv is not None
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(next((a for a in argv if not a.startswith("-")), ""))
    _did_you_mean(parser, argv)
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 1
    saved_argv = sys.argv
    if argv_given:  # an in-process call: this is the command the run records (run.json history)
        sys.argv = ["motorsynergy", *argv]
    try:
        check_environment()
        if args.command in _COMPILING_COMMANDS:
            from motorsynergy.rollouts.dispatch import use_compilation_cache

            use_compilation_cache()  # repeated runs of the same shapes compile once
        return int(args.func(args) or 0)
    except MotorsynergyError as exc:
        print(f"motorsynergy {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"motorsynergy {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        sys.argv = saved_argv


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
