"""``symne bench``: end-to-end smoke tests on a 2-DOF chain (tiny repeat counts), JSON schema, PNG, errors.

No timing is asserted anywhere: timings belong to the benchmark's output,
not to the test suite.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from symne.bench.cases import (
    CHECK_TOLERANCE,
    GROUPS,
    Case,
    Reference,
    State,
    check_output,
    numeric_cases,
)
from symne.bench.chains import random_dh_robot
from symne.bench.report import format_table, write_json
from symne.bench.runner import BenchOptions, bench, run_case
from symne.bench.timing import TimingOptions, measure
from symne.dynamics import coriolis_matrix

TINY = TimingOptions(repeat=1, min_time=1e-4)
STATUSES = {"ok", "skipped", "failed"}


@pytest.fixture(scope="module")
def run_2dof(tmp_path_factory):
    """One whole benchmark run on a 2-DOF spatial chain, shared by the tests below."""
    options = BenchOptions(timing=TINY, work_dir=tmp_path_factory.mktemp("generated"))
    return bench([random_dh_robot(2)], options)


# --- the random chains ------------------------------------------------------------------


def test_random_chain_is_deterministic_and_seeded():
    a, b = random_dh_robot(5), random_dh_robot(5)
    assert a.fingerprint() == b.fingerprint()
    assert random_dh_robot(5, seed=1).fingerprint() != a.fingerprint()
    assert a.dof == 5 and a.joint_types == "RRRRR"


def test_random_chain_is_spatial():
    # Twists well away from 0 and pi: no two consecutive axes parallel.
    for joint in random_dh_robot(12).joints:
        assert 0.2 * math.pi < abs(joint.placement.alpha) < 0.8 * math.pi


@pytest.mark.parametrize("bad", [0, -1, 2.5, True])
def test_random_chain_rejects_bad_dof(bad):
    with pytest.raises(ValueError, match="dof"):
        random_dh_robot(bad)


# --- timing -------------------------------------------------------------------------------


def test_measure_counts_calls():
    calls = []
    t = measure(calls.append, 1, options=TimingOptions(repeat=3, min_time=1e-4))
    assert t.calls % 3 == 0 and t.calls >= 3
    # The warm-up calls are not counted in t.calls but did run.
    assert len(calls) > t.calls
    assert 0 < t.best <= t.per_call and t.total > 0


@pytest.mark.parametrize("kwargs", [{"repeat": 0}, {"min_time": 0}, {"min_time": -1.0}])
def test_timing_options_are_validated(kwargs):
    with pytest.raises(ValueError):
        TimingOptions(**kwargs)


# --- the C loop ---------------------------------------------------------------------------


def test_c_loop_times_and_returns_the_function_results(tmp_path):
    from symne.bench.c_loop import OVERHEAD, CLoopCase, compiler, run_c_loop

    if compiler() is None:
        pytest.skip("no C compiler")
    (tmp_path / "toy.h").write_text(
        "void toy_sum(const double *q, const double *qd, double *out);\n"
        "void toy_outer(const double *q, double *out);\n"
    )
    (tmp_path / "toy.c").write_text(
        '#include "toy.h"\n'
        "void toy_sum(const double *q, const double *qd, double *out)"
        " { out[0] = q[0] + qd[0]; out[1] = q[1] * qd[1]; }\n"
        "void toy_outer(const double *q, double *out)"
        " { for (int i = 0; i < 2; ++i) for (int j = 0; j < 2; ++j) out[2 * i + j] = q[i] * q[j]; }\n"
    )
    cases = [CLoopCase("sum", "toy_sum", ("q", "qd"), 2), CLoopCase("outer", "toy_outer", ("q",), 4)]
    checks = [State.random(2, 1), State.random(2, 2)]
    got = run_c_loop(
        cases, tmp_path / "toy.c", tmp_path / "toy.h", tmp_path / "work", State.random(2, 0), checks, TINY, 2
    )
    assert set(got) == {"sum", "outer", OVERHEAD}
    for s, out in zip(checks, got["sum"].outputs, strict=True):
        np.testing.assert_allclose(out, [s.q[0] + s.qd[0], s.q[1] * s.qd[1]], rtol=1e-15)
    for s, out in zip(checks, got["outer"].outputs, strict=True):
        np.testing.assert_allclose(out, np.outer(s.q, s.q).ravel(), rtol=1e-15)
    assert got["sum"].timing.per_call > 0 and got["sum"].timing.calls >= 1


def test_the_harness_runs_a_stateful_call_after_its_setup_with_a_fixed_count_on_the_cpu_clock(tmp_path):
    """bench_observer's use: file-scope state, a setup statement, a call pattern, CPU time, fixed loops."""
    from symne.bench.c_loop import CPU, CLoopCase, compiler, run_harness

    if compiler() is None:
        pytest.skip("no C compiler")
    (tmp_path / "acc.h").write_text("void acc_add(double *acc, const double *q, double *out);\n")
    (tmp_path / "acc.c").write_text(
        '#include "acc.h"\n'
        "void acc_add(double *acc, const double *q, double *out) { *acc += q[0]; out[0] = *acc; }\n"
    )
    case = CLoopCase("acc", "acc_add", ("q",), 1, "acc_add(&total, {q}, {out})")
    got = run_harness(
        [case],
        [tmp_path / "acc.c"],
        ["acc.h"],
        tmp_path / "work",
        {"q": np.zeros((4, 2))},
        {"q": np.array([[1.0, 0.0], [2.0, 0.0]])},
        TimingOptions(repeat=3),
        include_dirs=[tmp_path],
        clock=CPU,
        declarations=["static double total;"],
        setup=["total = 10.0;"],
        loops=1000,
    )
    assert [float(o[0]) for o in got["acc"].outputs] == [11.0, 13.0]  # the setup ran once, before the checks
    assert got["acc"].timing.calls == 3000


# --- checks can fail ------------------------------------------------------------------


def test_check_catches_a_wrong_coriolis_matrix():
    robot = random_dh_robot(3)
    ref = Reference(robot, State.random(3, 5))
    good = coriolis_matrix(robot, ref.state.q, ref.state.qd)
    assert check_output("coriolis_matrix", good, ref, "ne_star") < 1e-12
    # A skew-symmetric perturbation keeps Mdot = C + C^T but breaks C qd = c.
    skew = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    assert check_output("coriolis_matrix", good + skew, ref, "ne_star") > 1e-3
    # The transpose keeps C + C^T but not C qd.
    assert check_output("coriolis_matrix", good.T, ref, "ne_star") > 1e-6


def test_a_wrong_case_is_reported_failed_not_timed():
    robot = random_dh_robot(2)
    n = robot.dof
    wrong = Case(
        "inverse_dynamics",
        "zeros",
        "nothing",
        "test",
        lambda s: (np.zeros, (n,)),
    )
    checks = [Reference(robot, State.random(n, 1))]
    result = run_case(wrong, robot, checks, State.random(n, 0), TINY)
    assert result.status == "failed" and result.timing is None
    assert "check failed" in result.note


def test_numeric_cases_cover_every_group():
    assert {c.group for c in numeric_cases(random_dh_robot(2))} == set(GROUPS)


# --- the whole run -----------------------------------------------------------------------


def test_bench_runs_every_case_and_checks_pass(run_2dof):
    (robot,) = run_2dof.robots
    assert robot.dof == 2
    assert {c.status for c in robot.cases} <= STATUSES
    failed = [f"{c.function} [{c.backend}]: {c.note}" for c in robot.cases if c.status == "failed"]
    assert failed == []
    ok = [c for c in robot.cases if c.status == "ok"]
    # The numeric API always runs, in every group.
    assert {c.group for c in ok if c.backend == "symne numeric"} == set(GROUPS)
    for c in ok:
        assert c.timing.per_call > 0 and c.timing.calls >= 1
        assert c.error <= CHECK_TOLERANCE
    for c in robot.cases:
        if c.status == "skipped":
            assert c.note  # always says why


def test_generated_code_is_benchmarked_when_available(run_2dof):
    pytest.importorskip("symengine")
    from symne.bench.c_loop import compiler

    (robot,) = run_2dof.robots
    ok = {(c.backend, c.route) for c in robot.cases if c.status == "ok" and c.group == "coriolis_matrix"}
    assert ("generated NumPy", "closed form, no CSE") in ok
    assert ("generated NumPy", "closed form, CSE") in ok
    assert ("generated NumPy", "NE*, N sweeps unrolled") in ok
    # The Christoffel C by the recursion, side by side with the closed form and the numeric API.
    assert ("generated NumPy", "NE* christoffel, N sweeps unrolled") in ok
    assert ("generated NumPy", "NE* christoffel, composite bodies") in ok
    assert ("symne numeric", "NE* christoffel, N sweeps") in ok
    if compiler() is not None:
        assert ("generated C, C loop", "NE*, N sweeps unrolled") in ok
        assert ("generated C, C loop", "NE* christoffel, N sweeps unrolled") in ok
        assert ("generated C, C loop", "NE* christoffel, composite bodies") in ok
    kinds = {rec["package"] for rec in robot.codegen}
    assert kinds == {"raw", "cse", "rec", "composite"}
    routes = {"rec": "NE*", "composite": "composite bodies"}
    for rec in robot.codegen:
        assert rec["generate_seconds"] > 0
        counts = rec["operation_counts"]["coriolis_matrix_christoffel"]
        assert counts["after_cse"] > 0
        assert counts["route"] == routes.get(rec["package"], "closed form")


def test_table_has_every_group_and_the_paper_line(run_2dof):
    text = format_table(run_2dof)
    for title in GROUPS.values():
        assert title in text
    assert "21.0x" in text  # the paper's 2.201 s / 0.105 s
    assert "symne.coriolis_matrix" in text


def _check_schema(data):
    assert data["schema"] == "symne-bench/1"
    assert isinstance(data["symne_version"], str)
    assert {"cpu", "cores", "machine", "system", "versions"} <= set(data["machine"])
    assert {"repeat", "min_time", "closed_form_max_dof", "raw_max_dof", "generated_max_dof", "seed"} <= set(
        data["options"]
    )
    assert data["robots"], "at least one robot"
    for robot in data["robots"]:
        assert isinstance(robot["robot"], str) and isinstance(robot["dof"], int)
        assert isinstance(robot["fingerprint"], str) and len(robot["fingerprint"]) == 16
        assert isinstance(robot["codegen"], list) and isinstance(robot["notes"], list)
        assert set(robot["limits"]) == {"closed_form_max_dof", "raw_max_dof", "generated_max_dof"}
        for case in robot["cases"]:
            assert case["group"] in GROUPS
            assert case["status"] in STATUSES
            for key in ("function", "route", "backend", "note"):
                assert isinstance(case[key], str)
            if case["status"] == "ok":
                timing = case["timing"]
                assert set(timing) == {"per_call", "best", "calls", "total"}
                assert timing["per_call"] > 0 and isinstance(timing["calls"], int)
                assert isinstance(case["error"], float)
            else:
                assert case["timing"] is None


def test_json_file_is_valid_and_matches_the_schema(run_2dof, tmp_path):
    path = write_json(run_2dof, tmp_path / "bench.json")
    data = json.loads(path.read_text())
    _check_schema(data)
    assert data["robots"][0]["dof"] == 2
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_json_reads_back_to_the_same_table(run_2dof, tmp_path):
    from symne.bench.report import read_json

    path = write_json(run_2dof, tmp_path / "bench.json")
    assert format_table(read_json(path)) == format_table(run_2dof)
    (tmp_path / "other.json").write_text('{"schema": "something-else"}')
    with pytest.raises(ValueError, match="symne bench JSON"):
        read_json(tmp_path / "other.json")


def test_plot_writes_a_png(run_2dof, tmp_path):
    pytest.importorskip("matplotlib")
    from symne.bench.plot import plot_scaling

    path = plot_scaling(run_2dof, tmp_path / "bench.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- the command line ------------------------------------------------------------------


def test_parse_dofs():
    from symne.bench.chains import parse_dofs

    assert parse_dofs("7") == [7]
    assert parse_dofs("2-4,7") == [2, 3, 4, 7]
    assert parse_dofs("20, 50,20") == [20, 50]
    for bad in ("", "a", "5-3", "0", "2-", "1-1000"):
        with pytest.raises(ValueError, match="--dof"):
            parse_dofs(bad)


def test_cli_writes_json_and_png(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    from symne.cli import main

    js, png = tmp_path / "b.json", tmp_path / "b.png"
    argv = ["bench", "--dof", "2", "--repeat", "1", "--min-time", "0.0001", "--no-libraries", "-q"]
    argv += ["--closed-form-max-dof", "0", "--generated-max-dof", "0", "--no-c-loop"]
    assert main(argv + ["--json", str(js), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "Coriolis matrix" in out and f"wrote {js}" in out
    data = json.loads(js.read_text())
    _check_schema(data)
    assert png.read_bytes()[:4] == b"\x89PNG"
    # The caps skip the generated cases and say which option did it.
    notes = {c["note"] for c in data["robots"][0]["cases"] if c["status"] == "skipped"}
    assert any("--closed-form-max-dof 0" in n for n in notes)
    assert any("--generated-max-dof 0" in n for n in notes)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["bench"], "expected a ROBOT"),
        (["bench", "--dof", "3-1"], "--dof"),
        (["bench", "--dof", "x"], "--dof"),
        (["bench", "--dof", "2", "--json", "/no/such/folder/b.json"], "does not exist"),
    ],
)
def test_cli_bad_input_is_one_line(argv, message, capsys):
    from symne.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("Error:") and message in err[0]


def test_deep_thread_compiles_what_the_default_recursion_limit_rejects():
    # The raw closed form prints sums of thousands of terms, which Python's
    # compiler nests as deeply as they are long.
    from symne.bench.generated import _in_deep_thread

    source = "x = " + " + ".join(["1.5"] * 60_000)
    with pytest.raises(RecursionError):
        compile(source, "<deep>", "exec")
    namespace = {}
    _in_deep_thread(lambda: exec(compile(source, "<deep>", "exec"), namespace))
    assert namespace["x"] == 1.5 * 60_000


# --- a default run that finishes: the raw closed form in C only when small (issue 13, item 5) ---


def test_every_line_of_the_table_fits_120_columns(run_2dof):
    from symne.bench.report import WIDTH

    assert WIDTH == 120
    lines = format_table(run_2dof).splitlines()
    assert max(len(line) for line in lines) <= WIDTH
    # The list wraps where the widths fall, and its order follows the measured times: read it whole.
    blocks, current = [], None
    for line in lines:
        if line.startswith("  calls timed: "):
            current = [line]
            blocks.append(current)
        elif current is not None and line.startswith("      "):
            current.append(line)
        else:
            current = None
    calls = [" ".join(part.strip() for part in block) for block in blocks]
    assert any("symne.coriolis_matrix;" in text or text.endswith("symne.coriolis_matrix") for text in calls)


def test_a_large_raw_closed_form_is_timed_in_numpy_and_not_compiled(tmp_path, monkeypatch):
    pytest.importorskip("symengine")
    import symne.bench.generated as generated

    monkeypatch.setattr(generated, "RAW_C_MAX_OPS", 10)  # every raw closed form counts as large
    options = BenchOptions(timing=TINY, work_dir=tmp_path, libraries=False, c_loop=True)
    (robot,) = bench([random_dh_robot(2)], options).robots
    raw = {c.backend: c for c in robot.cases if c.route == generated.ROUTE_CLOSED_RAW}
    assert raw[generated.BACKEND_NUMPY].status == "ok"
    for backend in (generated.BACKEND_C, generated.BACKEND_C_LOOP):
        assert raw[backend].status == "skipped" and "--raw-c compiles it" in raw[backend].note
    assert not list((tmp_path / f"{robot.robot}_raw").glob("*.c"))  # not even printed as C
    record = next(r for r in robot.codegen if r["package"] == "raw")
    assert "c_source_bytes" not in record and "(no C)" in record["summary"]


def test_raw_c_compiles_it_anyway(tmp_path, monkeypatch):
    pytest.importorskip("symengine")
    pytest.importorskip("cffi")
    import symne.bench.generated as generated
    from symne.bench.c_loop import compiler

    if compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setattr(generated, "RAW_C_MAX_OPS", 10)
    options = BenchOptions(timing=TINY, work_dir=tmp_path, libraries=False, c_loop=False, raw_c=True)
    (robot,) = bench([random_dh_robot(2)], options).robots
    raw = {c.backend: c for c in robot.cases if c.route == generated.ROUTE_CLOSED_RAW}
    assert raw[generated.BACKEND_C].status == "ok"


def test_progress_lines_carry_the_time_and_a_long_step_is_not_silent(capsys):
    import time

    from symne.cli.bench import _Progress

    with _Progress(enabled=True, every=0.05) as say:
        say("compiling something big")
        time.sleep(0.4)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0] == "  [    0 s] compiling something big"
    assert any(line.endswith("... still running: compiling something big") for line in lines[1:])
    with _Progress(enabled=False) as say:
        say("quiet")
    assert capsys.readouterr().err == ""
