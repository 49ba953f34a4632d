"""Equation citations against the list of the seeds' numbered equations (docs/equations.toml).

Code cites an equation as ``<paper> eq. <tag>`` (paper Hahn or Nanua, one tag per citation), so
that a grep for the citation finds its implementation. These tests hold the tree to the list:
every tag is cited by an implementation (the Rust sources under crates/*/src, the Python
package) or carries a note why none is needed, and every citation anywhere in the code, the
presets and the tests names a tag of the list.
"""

import re
import tomllib
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LIST = ROOT / "docs" / "equations.toml"
PAPERS = {"hahn": "Hahn", "nanua": "Nanua"}
KEYS = {"tag", "what", "note", "correction", "remark"}

CITATION = re.compile(r"\b(Hahn|Nanua)\s+(eqs?)\.\s*([0-9]+[a-z]?|[ab][0-9]+)(?![0-9a-z])")
# a tag written after the paper's name without "eq.": (Hahn 12a), Hahn (3a), Hahn's 23e, Nanua (9), Nanua b2
SHORT_FORM = re.compile(r"\b(?:Hahn|Nanua)(?:'s)?\s+\(?(?:[0-9]{1,2}[a-f]?|[ab][0-9]{1,2})(?![0-9A-Za-z])(?!\.[0-9])(?!\s*(?:mm|cm|m|s|Hz|kg)\b)")


def entries() -> dict[str, list[dict[str, str]]]:
    with LIST.open("rb") as f:
        data = tomllib.load(f)
    assert set(data) == set(PAPERS), f"{LIST}: expected the tables {sorted(PAPERS)}, found {sorted(data)}"
    return {PAPERS[key]: value for key, value in data.items()}


def implementation_files() -> list[Path]:
    """Where an implementation lives: the Rust sources (not their tests or benches) and the package."""
    return sorted([*ROOT.glob("crates/*/src/**/*.rs"), *ROOT.glob("python/servohex/**/*.py")])


def citing_files() -> list[Path]:
    """Every file whose citations must name a listed tag: the implementations, the Rust tests and
    benches, the presets, the stubs and the Python tests."""
    extra = [
        *ROOT.glob("crates/*/tests/**/*.rs"),
        *ROOT.glob("crates/*/benches/**/*.rs"),
        *ROOT.glob("python/servohex/**/*.pyi"),
        *ROOT.glob("python/servohex/presets/*.toml"),
        *ROOT.glob("tests/python/**/*.py"),
    ]
    return sorted({*implementation_files(), *extra} - {Path(__file__).resolve()})


def citations(paths: list[Path]) -> Iterator[tuple[str, int, str, str, str]]:
    """(file, line, paper, "eq" or "eqs", tag) of every citation in `paths`."""
    for path in paths:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for m in CITATION.finditer(line):
                yield str(path.relative_to(ROOT)), number, m.group(1), m.group(2), m.group(3)


def groups(tags: list[str]) -> set[str]:
    """Group numbers that stand for lettered equations (13 for 13a … 13d), as the papers cite them."""
    return {t[:-1] for t in tags if t[-1].isalpha() and t[:-1].isdigit()}


def test_the_list_is_well_formed() -> None:
    for paper, items in entries().items():
        tags = [e.get("tag", "") for e in items]
        assert len(tags) == len(set(tags)), f"{paper}: repeated tags {sorted({t for t in tags if tags.count(t) > 1})}"
        for e in items:
            assert set(e) <= KEYS, f"{paper} {e.get('tag')}: unknown keys {sorted(set(e) - KEYS)} (allowed: {sorted(KEYS)})"
            assert re.fullmatch(r"[0-9]+[a-z]?|[ab][0-9]+", e.get("tag", "")), f"{paper}: malformed tag {e.get('tag')!r}"
            assert e.get("what"), f"{paper} eq. {e['tag']}: no `what`"
            # a seed equation that is wrong is implemented as corrected and cited there
            assert not ("note" in e and "correction" in e), f"{paper} eq. {e['tag']}: a corrected equation is implemented, not noted"


def test_both_papers_are_complete() -> None:
    """The list holds the numbered equations of both seeds (75 of Hahn, 34 of Nanua)."""
    tags = {paper: [e["tag"] for e in items] for paper, items in entries().items()}
    assert len(tags["Hahn"]) == 75 and tags["Hahn"][0] == "1a" and tags["Hahn"][-1] == "25c"
    assert tags["Nanua"] == [str(k) for k in range(1, 20)] + [f"a{k}" for k in range(1, 6)] + [f"b{k}" for k in range(1, 11)]


def test_every_equation_is_implemented_or_noted() -> None:
    cited = {(paper, tag) for _, _, paper, _, tag in citations(implementation_files())}
    missing = [f"{paper} eq. {e['tag']}" for paper, items in entries().items() for e in items if "note" not in e and (paper, e["tag"]) not in cited]
    assert not missing, f"no implementation cites {missing} and the list gives no note why none is needed ({LIST.relative_to(ROOT)})"


def test_every_citation_names_a_listed_equation() -> None:
    tags = {paper: [e["tag"] for e in items] for paper, items in entries().items()}
    wrong = []
    for path, line, paper, eq, tag in citations(citing_files()):
        if eq != "eq":
            wrong.append(f"{path}:{line}: '{paper} {eq}.': cite one tag per 'eq.'")
        elif tag not in tags[paper] and tag not in groups(tags[paper]):
            wrong.append(f"{path}:{line}: {paper} eq. {tag} is not an equation of the list")
    assert not wrong, "\n".join(wrong)


def test_citations_use_the_one_form() -> None:
    short = []
    for path in citing_files():
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            short += [f"{path.relative_to(ROOT)}:{number}: {m.group(0)!r}" for m in SHORT_FORM.finditer(line)]
    assert not short, "write the citation as '<paper> eq. <tag>':\n" + "\n".join(short)


@pytest.mark.parametrize(
    ("line", "found"),
    [
        ("/// a_AI = ... (Hahn eq. 13c).", [("Hahn", "eq", "13c")]),
        ("(Hahn eq. 11c, Hahn eq. 11d)", [("Hahn", "eq", "11c"), ("Hahn", "eq", "11d")]),
        ("Nanua eq. b10 without its damping", [("Nanua", "eq", "b10")]),
        ("Hahn eqs. 12c, 12d", [("Hahn", "eqs", "12c")]),
        ("Hahn eq. 11bx", []),
        ("Hahn sec. 4, Hahn Fig. 9, Hahn 2005", []),
    ],
)
def test_the_citation_pattern(line: str, found: list[tuple[str, str, str]]) -> None:
    assert [m.group(1, 2, 3) for m in CITATION.finditer(line)] == found


@pytest.mark.parametrize(
    ("line", "short"),
    [
        ("(Hahn 12a)", True),
        ("Hahn (3a)", True),
        ("Hahn's 23e", True),
        ("Nanua (9)", True),
        ("Nanua b2", True),
        ("Hahn 2005", False),
        ("Nanua's 2 mm step", False),
        ("Nanua: 0.058 s", False),
    ],
)
def test_the_short_form_pattern(line: str, short: bool) -> None:
    assert bool(SHORT_FORM.search(line)) == short
