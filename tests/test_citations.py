"""Every citation in src/ and docs/ resolves: to a section of docs/reference.md, not to notes outside the repo."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted([*ROOT.joinpath("src").rglob("*.py"), *ROOT.joinpath("docs").glob("*.md"), ROOT / "README.md"])
#: Pointers to documents a reader of this repository cannot open.
FORBIDDEN = re.compile(r"reference/original-|\.\./shared|STYLE rule|DESIGN\.md|§\s?\d")


def _sections() -> set[str]:
    text = (ROOT / "docs" / "reference.md").read_text()
    return {m.group(1).strip() for m in re.finditer(r"^#{1,3} (.+)$", text, flags=re.M)}


def _anchor(title: str) -> str:
    return re.sub(r"[^a-z0-9 \-]", "", title.lower()).replace(" ", "-")


def test_no_citation_points_outside_the_repository() -> None:
    bad = [f"{p.relative_to(ROOT)}:{i}" for p in FILES if p.name != "reference.md"
           for i, line in enumerate(p.read_text().splitlines(), 1) if FORBIDDEN.search(line)]  # fmt: skip
    assert bad == []


def test_every_cited_reference_section_exists() -> None:
    sections = _sections()
    anchors = {_anchor(s) for s in sections}
    assert {"Synergy settings table", "Energy term", "SAC", "Papers"} <= sections
    cited, linked = set(), set()
    for p in FILES:
        text = re.sub(r"\s*\n\s*(?:#:?\s*)?", " ", p.read_text())  # citations may wrap over lines and comments
        for m in re.finditer(r"docs/reference\.md, ('[^']+'(?:, '[^']+')*)", text):
            cited |= set(re.findall(r"'([^']+)'", m.group(1)))
        linked |= set(re.findall(r"\(reference\.md#([a-z0-9\-]+)\)", text))
    assert cited and linked
    assert cited - sections == set()
    assert linked - anchors == set()


def test_every_test_file_named_in_the_docs_exists() -> None:
    """The docs and docstrings point at the tests that check a claim; a moved test must not leave a dead name."""
    named = {m.group(0) for p in [*FILES, *ROOT.joinpath("tests").rglob("*.py"), ROOT / "pyproject.toml"]
             for m in re.finditer(r"tests/[\w/]+\.py", p.read_text())}
    assert named and sorted(n for n in named if not (ROOT / n).is_file()) == []
