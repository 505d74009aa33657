"""The project's own documentation: docs/formats.md is what the code, --help and README cite."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FORMATS = ROOT / "docs" / "formats.md"
CITED_HEADINGS = ("Inputs", "Robot logs", "Labels and sidecars", "Output", "provenance", "Exit codes")


def _project_texts():
    for sub in ("src", "tests", "docs", "benchmarks", "scripts"):
        for p in (ROOT / sub).rglob("*"):
            if p.is_file() and p.suffix in (".py", ".md", ".sh", ".js", ".html", ".txt", ".toml"):
                yield p
    yield ROOT / "README.md"
    yield ROOT / "pyproject.toml"


def test_formats_document_has_the_cited_sections():
    headings = re.findall(r"^#{2,3} (.+)$", FORMATS.read_text(encoding="utf-8"), flags=re.M)
    for h in CITED_HEADINGS:
        assert h in headings, f"docs/formats.md lacks the section {h!r}"


def test_no_citation_of_an_outside_specification():
    word = "CONTRA" + "CTS"  # spelled apart so this file does not match itself
    offenders = [str(p.relative_to(ROOT)) for p in _project_texts() if word in p.read_text(encoding="utf-8", errors="replace")]
    assert offenders == []


def test_sections_cited_in_the_code_exist():
    headings = {h.strip() for h in re.findall(r"^#{2,3} (.+)$", FORMATS.read_text(encoding="utf-8"), flags=re.M)}
    cited = set()
    for p in _project_texts():
        for m in re.finditer(r"docs/formats\.md, ([A-Z][a-z]+(?: [a-z]+)*)", p.read_text(encoding="utf-8", errors="replace")):
            cited.add(m.group(1))
        for m in re.finditer(r"formats\.md#([a-z-]+)", p.read_text(encoding="utf-8", errors="replace")):
            cited.add(next((h for h in headings if h.lower().replace(" ", "-") == m.group(1)), m.group(1)))
    assert cited, "nothing cites docs/formats.md"
    assert cited <= headings, f"cited sections missing from docs/formats.md: {sorted(cited - headings)}"
