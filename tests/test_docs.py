"""Every design citation in the repository resolves inside it (docs/design.md): the code cited
a "DESIGN §n" and errata that no file of the repository defined (E5 was defined nowhere)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DESIGN = ROOT / "docs" / "design.md"
SOURCES = ("model", "mjcf", "validation", "viz", "envs", "tests", "tools", "docs")
SUFFIXES = {".py", ".c", ".md", ".toml", ".xml"}

SECTION = re.compile(r"docs/design\.md §(\d+(?:\.\d+)?)")
#: the environments' document, cited as docs/envs.md §N (its own numbered sections)
ENVS = ROOT / "docs" / "envs.md"
ENVS_SECTION = re.compile(r"docs/envs\.md §(\d+(?:\.\d+)?)")
ERRATA = re.compile(r"\berrat(?:um|a) (E\d+(?:(?:, | and )E\d+)*)")
OUTSIDE = re.compile(r"\bDESIGN(?: §| E\d| erratum)|DEVELOPERS\.md|\.\./shared/")


def _files():
    yield from (ROOT / name for name in ("README.md", "pyproject.toml", "Makefile"))
    for folder in SOURCES:
        yield from (p for p in (ROOT / folder).rglob("*") if p.suffix in SUFFIXES and p.is_file())


def _defined() -> tuple[set[str], set[str]]:
    text = DESIGN.read_text()
    sections = set(re.findall(r"^##+ (\d+(?:\.\d+)?)\.? ", text, flags=re.M))
    errata = set(re.findall(r"^- \*\*(E\d+)\.\*\*", text, flags=re.M))
    return sections, errata


def test_the_design_defines_its_sections_and_each_erratum_once():
    text = DESIGN.read_text()
    sections, errata = _defined()
    assert {"1", "2", "3", "4", "4.1", "4.2", "5", "6", "7", "8"} <= sections
    assert errata == {f"E{i}" for i in range(1, 8)}
    for name in errata:  # defined once: one bullet each
        assert len(re.findall(rf"^- \*\*{name}\.\*\*", text, flags=re.M)) == 1


def test_every_citation_in_the_repository_resolves_to_the_design():
    sections, errata = _defined()
    envs_sections = set(re.findall(r"^##+ (\d+(?:\.\d+)?)\.? ", ENVS.read_text(), flags=re.M))
    unresolved, outside, cited = [], [], 0
    for path in _files():
        if path == Path(__file__):
            continue
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            where = f"{path.relative_to(ROOT)}:{n}"
            for section in SECTION.findall(line):
                cited += 1
                if section not in sections:
                    unresolved.append(f"{where}: §{section}")
            for section in ENVS_SECTION.findall(line):
                cited += 1
                if section not in envs_sections:
                    unresolved.append(f"{where}: docs/envs.md §{section}")
            for group in ERRATA.findall(line):
                for name in re.findall(r"E\d+", group):
                    cited += 1
                    if name not in errata:
                        unresolved.append(f"{where}: {name}")
            if OUTSIDE.search(line):
                outside.append(f"{where}: {line.strip()[:80]}")
    assert unresolved == [] and outside == []
    assert cited >= 30  # the code does cite it: a pattern that matched nothing would pass empty
