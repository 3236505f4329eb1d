"""Every measured figure in README.md and docs/ traces to a committed result file (see tests/figures.py).

A figure passes when a ``<!-- figures: FILE -->`` marker sits above its block
and each of its numbers appears verbatim in FILE, which names the machine.
The figures that do not yet are listed, one per line, in
tests/figures_untraced.txt: the list may only shrink.  A new figure without
a source fails here; a figure traced since, or gone, must leave the list.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import figures

LEDGER = Path(__file__).with_name("figures_untraced.txt")


def ledger() -> Counter:
    lines = [ln for ln in LEDGER.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    return Counter(tuple(ln.split("\t", 1)) for ln in lines)


def untraced_now() -> Counter:
    return Counter((p.split(":", 1)[0], p.split(": ", 1)[1].split("'")[1]) for p in figures.problems())


def test_every_figure_is_traced_or_a_known_gap():
    now, known = untraced_now(), ledger()
    new = now - known
    assert not new, (
        "figures with no committed source (add '<!-- figures: benchmarks/results/FILE -->' above the block,"
        " see docs/testing.md):\n" + "\n".join(p for p in figures.problems() if _key(p) in new)
    )
    fixed = known - now
    assert not fixed, "traced or gone; remove from tests/figures_untraced.txt:\n" + "\n".join(
        "\t".join(k) for k in fixed
    )


def _key(problem: str) -> tuple[str, str]:
    return problem.split(":", 1)[0], problem.split(": ", 1)[1].split("'")[1]


def test_the_traced_figures_are_checked_against_their_files():
    # The mechanism itself: a marked figure whose number is not in the file is a problem.
    text = "<!-- figures: benchmarks/results/readme-lwr3.txt -->\n| x | 714 ns | 715 ns |\n"
    path = figures.ROOT / "docs" / "_figures_selftest.md"
    try:
        path.write_text(text)
        found = [p for p in figures.problems() if "_figures_selftest" in p]
    finally:
        path.unlink()
    assert found == [
        "docs/_figures_selftest.md:2: '715 ns': 715 is not in benchmarks/results/readme-lwr3.txt"
    ]


def test_figure_detection():
    line = "takes 2.44 us (target < 5 us), 304 928 samples/s, 28.3x, error 1.3e-12, `--dof 7` 0.51 s"
    path = figures.ROOT / "docs" / "_figures_detect.md"
    try:
        path.write_text(line + "\n")
        found = [f.text for f in figures.figures(path)]
    finally:
        path.unlink()
    assert found == ["2.44 us", "304 928 samples/s", "28.3x", "1.3e-12", "0.51 s"]
    assert figures.numbers("370 000-400 000 samples/s") == ["370000", "400000"]


def test_the_results_headers_tell_the_two_epyc_machines_apart():
    # benchmarks/cpu_line.py: "AMD EPYC" alone named two CPUs whose NumPy trigonometry differs.
    import importlib.util

    spec = importlib.util.spec_from_file_location("cpu_line", figures.ROOT / "benchmarks" / "cpu_line.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    block = (
        "model name\t: AMD EPYC\ncpu family\t: {family}\nmodel\t\t: {model}\nflags\t\t: fpu sse2 {flags}\n\n"
    )
    zen3 = module.cpu_line(block.format(family=25, model=1, flags="avx2") + "processor\t: 1\n")
    zen5 = module.cpu_line(block.format(family=26, model=2, flags="avx2 avx512f avx512bw"))
    assert zen3.startswith("AMD EPYC (family 25, model 1, no AVX-512), ")
    assert zen5.startswith("AMD EPYC (family 26, model 2, AVX-512), ")
    assert module.cpu_line("").endswith(" cores") and figures.MACHINE.search(module.cpu_line(""))
