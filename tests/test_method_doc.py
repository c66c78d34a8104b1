"""docs/method.md is what the code cites: every docs/NAME.md anchor cited in the code names an
existing heading, and the plug-ins cite no file outside the repository."""

from __future__ import annotations

import re

import pytest

from .conftest import ROOT

CITE = re.compile(r"docs/([\w-]+\.md)#([\w-]+)")
OUTSIDE = re.compile(r"\b(SPEC|DESIGN)(\.md)?\b|\b[Ii]ssues? #?\d+")


def slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    s = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return s.replace(" ", "-")


def anchors(doc: str) -> set[str]:
    text = (ROOT / "docs" / doc).read_text()
    return {slug(m.group(1)) for m in re.finditer(r"^#{1,6}\s+(.+)$", text, re.M)}


def _sources(*dirs: str):
    for d in dirs:
        yield from sorted((ROOT / d).rglob("*.py"))


def test_slug_rule():
    assert slug("The grid B") == "the-grid-b"
    assert slug("Kinematics") == "kinematics"
    assert slug("Forward kinematics in closed form") == "forward-kinematics-in-closed-form"


def test_method_has_the_stable_sections():
    want = {"kinematics", "the-grid-b", "safety", "the-lower-bound", "the-discrete-local-optimiser"}
    assert want <= anchors("method.md")


def test_every_cited_anchor_exists():
    cited = []
    for f in _sources("framework", "seeders", "optimisers", "tests"):
        for m in CITE.finditer(f.read_text()):
            cited.append((f.relative_to(ROOT), m.group(1), m.group(2)))
    assert cited, "the code cites docs/method.md"
    missing = [(str(f), doc, a) for f, doc, a in cited
               if not (ROOT / "docs" / doc).exists() or a not in anchors(doc)]
    assert missing == []


@pytest.mark.parametrize("folder", ["framework", "seeders", "optimisers"])
def test_plugins_cite_only_the_repository(folder):
    bad = [f"{f.relative_to(ROOT)}:{i}: {line.strip()}"
           for f in _sources(folder)
           for i, line in enumerate(f.read_text().splitlines(), 1) if OUTSIDE.search(line)]
    assert bad == []
