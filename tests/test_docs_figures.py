"""Every measured figure in the prose of docs/*.md names where it comes from.

A figure (a percentage, a time, a number with a decimal point or a thousands separator)
must sit in a section that names its source: a command that regenerates it (``polhom ...``,
``python benchmarks/...``, ``python examples/...``, ``python -m pytest``), a results file
(``benchmarks/results/*.json``, a run's ``results.json``), a doctest, a test, or the page
that holds it (a link to another ``docs/*.md``). A figure measured once while deciding, that
no command regenerates, says so ("measured once"); one of the thesis' says so ("the thesis reports"). Thesis references (Section 7.1, Table
6.2) and settings written as ``name = value`` or ``> value`` are not figures.
"""

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"

FIGURE = re.compile(r"(?<![\w./-])(\d+(?:\.\d+)?\s?(?:ms|s)\b|\d+(?:\.\d+)?\s?%|\d{1,3}(?:,\d{3})+|\d+\.\d+)")
THESIS = re.compile(r"(?:Sections?|Tables?|Chapters?|Figs?\.|Figures?|Definitions?|Defs?\.|Eq\.|Algorithms?)"
                    r"\s+\d+(?:\.\d+)*(?:\s*(?:[,/–-]|and)\s*\d+(?:\.\d+)*)*")
SETTING = re.compile(r"(?:[=<>≤≥]|\bin \[)\s*-?\d[\d.,]*")
SOURCE = re.compile(
    r"`(?:polhom [a-z]|python (?:-m pytest|benchmarks/|examples/)|[^`]*benchmarks/results/[^`]*|[^`]*results\.(?:json|md|csv)"
    r"|[^`]*\.npz|tests/test_\w+\.py|docs/\w+\.md)"
    r"|\]\(\w+\.md(?:#[\w-]+)?\)|measured\s+once|the\s+thesis\s+reports")
COMMAND = re.compile(r"(?m)^(?:polhom |python (?:benchmarks|examples)/|>>> )")


def _sections(text: str):
    """(heading, prose without code blocks, the whole section) of a Markdown page."""
    prose = re.sub(r"```.*?```", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    whole, plain = re.split(r"(?m)^(#+ .*)$", text), re.split(r"(?m)^(#+ .*)$", prose)
    heads = ["(top of the page)"] + whole[1::2]
    return zip(heads, plain[0::2], whole[0::2])


def figures_without_a_source(text: str) -> list[tuple[str, list[str]]]:
    """The sections of a page whose prose has figures but names no source for them."""
    out = []
    for head, prose, whole in _sections(text):
        figs = FIGURE.findall(SETTING.sub(" ", THESIS.sub(" ", prose)))
        if figs and not (SOURCE.search(prose) or SOURCE.search(head) or COMMAND.search(whole)):
            out.append((head, figs))
    return out


@pytest.mark.parametrize("page", sorted(p.name for p in DOCS.glob("*.md")))
def test_every_figure_in_the_docs_names_its_source(page):
    assert figures_without_a_source((DOCS / page).read_text()) == []


def test_the_figure_check_can_fail():
    page = "# A page\n\nThe search took 12.5 s and covered 35% of the states.\n"
    assert figures_without_a_source(page) == [("# A page", ["12.5 s", "35%"])]
    assert figures_without_a_source(page + "\n(`python benchmarks/bench_lattice.py`)\n") == []
    assert figures_without_a_source("Rajendran (2009), Table 6.2, Section 7.1; ε = 0.2, `> 0.5`.\n") == []
    assert figures_without_a_source("## E1\n\n```bash\npolhom run E1 --out runs/E1\n```\n\n23 s end to end.\n") == []
