"""The verify report as a user reads it: witnesses whole in JSON, a table that says what it shows."""

from __future__ import annotations

import json
import re

from symne.verify import verify_variants
from symne.verify.algebras import abbreviate
from symne.verify.report import witness_text


def _terms(text: str) -> int:
    return len(re.split(r" [+-] ", text))


def test_json_witnesses_hold_the_whole_polynomial():
    report = verify_variants(3, variants=["0000", "0100"])
    for r in report.variants:
        w = json.loads(report.to_json())["variants"][report.variants.index(r)]["witness"]
        assert "..." not in w["value"]
        assert _terms(w["value"]) == w["terms"] == r.witness["terms"]


def test_a_huge_polynomial_is_cut_after_whole_terms():
    text = " - ".join(f"{k}*x{k}*y" for k in range(1, 400))
    short = abbreviate(text, limit=100)
    kept, tail = short.split(" + ... ")
    assert len(kept) <= 100 and not kept.endswith(("+", "-")) and text.startswith(kept)
    assert tail == f"({399 - _terms(kept)} more terms)"
    assert abbreviate("a*b - c", limit=100) == "a*b - c"


def test_the_witness_column_says_where_and_how_large():
    assert witness_text(None) == "-"
    split = {"entry": [1, 1], "value": "x", "terms": 18, "link": 2, "part": "inertia"}
    assert witness_text(split) == "(1, 1) in link 2 (inertia), 18 terms"
    assert witness_text({"entry": [2, 3], "value": "5", "trial": 0, "prime": 7}) == "(2, 3), mod p = 7"
    table = verify_variants(3).table()
    header, rule, *rows = table.splitlines()
    assert "first non-zero entry of Mdot - C* - C*^T" in header and "C* = Christoffel C" in header
    assert "(1, 1) in link 2 (mass), 18 terms" in table
    # The legend explains the (1, 1) and the Christoffel column, without breaking "(1, 1)" over lines.
    assert "hence (1, 1);" in " ".join(line.strip() for line in rows)
    assert not any(line.endswith("(1,") for line in rows)
    assert any(line.startswith("C* = Christoffel C: whether C* is the Coriolis matrix") for line in rows)


def _progress_log():
    log = {"total": [], "steps": []}

    def progress(total, step=None):
        (log["total"].append(total) if total is not None else log["steps"].append(step))

    return log, progress


def test_progress_counts_time_not_problems():
    # The ETA of `symne verify --dof 40` stayed at seconds while the run slowed down: the last links'
    # problems take most of the time (benchmarks/verify_eta.py measures it).
    from symne.verify.engines import cost

    for jobs in (1, 2):
        log, progress = _progress_log()
        verify_variants(5, progress=progress, jobs=jobs)
        assert len(log["total"]) == 1 and sum(log["steps"]) == log["total"][0]
    keys = [(k, part) for k in range(1, 17) for part in ("mass", "inertia")]
    first_half = sum(cost(key) for key in keys if key[0] <= 8)
    assert first_half < 0.1 * sum(cost(key) for key in keys)
    assert cost((16, "mass")) > cost((16, "inertia")) > cost((8, "mass"))
    assert cost((None, "all")) == 1
