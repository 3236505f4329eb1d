"""Measured figures in README.md and docs/*.md, and the committed files they come from.

The rule (docs/testing.md, "Figures"): every measured figure -- a number with
a unit of time, memory or rate, a speed ratio such as ``28x``, an observed
error such as ``3.9e-12`` -- sits in a block (a paragraph, list or table:
lines up to the next blank line) that a marker line right above names the
source of::

    <!-- figures: benchmarks/results/readme-lwr3.txt -->
    | NE* `C*`, generated C, in a C loop | 714 ns | 1.0x |

Each number of each figure must appear verbatim in one of the named files
(several: ``<!-- figures: a.txt, b.json -->``), and each file must name the
machine it ran on.  ``<!-- figures: not measured: why -->`` names no file,
for numbers that are not measurements (tolerances, inputs, the paper's own
numbers).  Numbers in code spans and code blocks, and limits written
``< 2 s``/``>= 200 000``, are not figures.  Figures not traced yet are
listed in tests/figures_untraced.txt (tests/test_figures.py).

``python -m tests.figures`` lists every figure with no marker or with a
number its source lacks; ``python -m tests.figures --ledger`` prints them in
the ledger's format (after a merge moved lines: review the diff, the list
should only lose lines).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ("README.md", "docs")

_NUM = r"\d+(?:[ ,]\d{3})*(?:\.\d+)?"
_UNIT = r"(?:ns|us|µs|ms|s|MiB|GiB|KiB|samples/s|k samples/s|x)"
# A figure: a number (or a range) with a unit, or an error like 1e-15;
# not a limit (after <, >, =) and not part of a word or a longer number.
FIGURE = re.compile(
    r"(?<![<>=\w.+-])(?<!\d )(?<!\d,)(?<!< )(?<!> )(?<!<= )(?<!>= )"
    rf"(?:{_NUM}(?:\s?-\s?{_NUM})?\s?{_UNIT}(?![\w/])|\d(?:\.\d+)?e-\d+)"
)
MARKER = re.compile(r"^\s*<!--\s*figures:\s*(.*?)\s*-->\s*$")
MACHINE = re.compile(r"x86_64|aarch64|arm64|\bcores?\b|\bCPU\b", re.I)


@dataclass(frozen=True)
class Figure:
    doc: str
    line: int
    text: str
    marker: str | None  # the marker's text, None if the block has none


def documents() -> list[Path]:
    out = []
    for name in DOCS:
        path = ROOT / name
        out += sorted(path.glob("*.md")) if path.is_dir() else [path]
    return out


def figures(path: Path) -> list[Figure]:
    """Every figure of a document, with the marker of its block."""
    doc = path.relative_to(ROOT).as_posix()
    marker, fenced, out = None, False, []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if fenced:
            continue
        found = MARKER.match(line)
        if found:
            marker = found.group(1)
            continue
        if not line.strip():
            marker = None  # a marker covers one block
            continue
        prose = re.sub(r"`[^`]*`", "", line)
        out += [Figure(doc, number, m.group(0), marker) for m in FIGURE.finditer(prose)]
    return out


def numbers(figure_text: str) -> list[str]:
    """The numbers of a figure, thousands separators removed: ``"370 000-400 000"`` -> 370000, 400000."""
    found = re.findall(_NUM + r"(?:e-\d+)?", figure_text)
    return [re.sub(r"(?<=\d)[ ,](?=\d{3})", "", n) for n in found]


def _normalised(text: str) -> str:
    return re.sub(r"(?<=\d)[ ,](?=\d{3}\b)", "", text)


def in_source(number: str, text: str) -> bool:
    return re.search(rf"(?<![\d.]){re.escape(number)}(?![\d])(?!\.\d)", text) is not None


def sources(marker: str) -> list[str] | None:
    """The files a marker names, or None for a "not measured" marker."""
    if marker.startswith("not measured:"):
        return None
    return [s.strip() for s in marker.split(",") if s.strip()]


def problems() -> list[str]:
    """Every figure that is not traced as the rule asks, one line each."""
    out, texts = [], {}
    for path in documents():
        for fig in figures(path):
            where = f"{fig.doc}:{fig.line}: {fig.text!r}"
            if fig.marker is None:
                out.append(f"{where}: no '<!-- figures: ... -->' marker above its block")
                continue
            names = sources(fig.marker)
            if names is None:
                continue
            for name in names:
                if name not in texts:
                    source = ROOT / name
                    texts[name] = _normalised(source.read_text()) if source.is_file() else None
                    if texts[name] is None:
                        out.append(f"{where}: source {name} is not a committed file")
                    elif not MACHINE.search(texts[name]):
                        out.append(f"{where}: source {name} does not name the machine")
            present = [texts[n] for n in names if texts.get(n)]
            for number in numbers(fig.text):
                if not any(in_source(number, t) for t in present):
                    out.append(f"{where}: {number} is not in {', '.join(names)}")
    return out


LEDGER_HEADER = (
    "# Figures in README.md and docs/ with no committed source yet (tests/test_figures.py): doc<TAB>figure.\n"
    '# This list may only shrink: trace a figure (docs/testing.md, "Figures") and delete its line.'
)


def _ledger_line(problem: str) -> str:
    doc, rest = problem.split(":", 1)[0], problem.split(": ", 1)[1]
    return f"{doc}\t{rest.split(chr(39))[1]}"


if __name__ == "__main__":
    import sys

    if "--ledger" in sys.argv:
        print(LEDGER_HEADER)
        for line in problems():
            print(_ledger_line(line))
        raise SystemExit(0)
    found = problems()
    for line in found:
        print(line)
    print(f"{len(found)} figures not traced (tests/figures_untraced.txt lists the known ones)")
