"""One exception type for every user-facing problem.

Why one type: the CLI turns it into a single line and a non-zero exit, and
library users can catch it without knowing which layer raised it. Messages say
*what* is wrong, *where* (file, array, argument), what was expected versus
found, and *how to fix it*.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable

__all__ = ["MotorsynergyError", "closest_names", "require_names"]


class MotorsynergyError(ValueError):
    """A problem with user input or data on disk, with a message that says how to fix it."""

    def __init__(self, what: str, *, where: str | None = None, fix: str | None = None) -> None:
        self.what = what
        self.where = where
        self.fix = fix
        parts = []
        if where:
            parts.append(f"{where}: ")
        parts.append(what)
        if fix:
            parts.append(f" — fix: {fix}")
        super().__init__("".join(parts))


def require_names(required: Iterable[str], found: Collection[str], *, kind: str, where: str, fix: str) -> None:
    """Refuse ``found`` (the arrays of a file, the columns of a table) when a ``required`` name is absent.

    The message lists every missing name and every name there is, so that a file written by another
    version, or by another command, is recognised at once.
    """
    missing = [name for name in required if name not in found]
    if missing:
        raise MotorsynergyError(f"missing {kind} {missing}; found {list(found)}", where=where, fix=fix)


def closest_names(unknown: Iterable[str], options: Iterable[str]) -> str:
    """`` (closest: typo → name, other)`` for the unknown names that have near matches among ``options``.

    Near means :func:`difflib.get_close_matches` (at most 3, similarity >= 0.5). Empty when no name has
    one, so that a message never shows an empty list of hints.
    """
    import difflib

    options = list(options)
    pairs = [f"{name} → {', '.join(close)}" for name in unknown
             if (close := difflib.get_close_matches(name, options, n=3, cutoff=0.5))]
    return f" (closest: {'; '.join(pairs)})" if pairs else ""
