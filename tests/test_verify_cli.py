"""``symne verify``: output, JSON schema, certificates and exit codes."""

from __future__ import annotations

import json

import pytest

from symne.cli import main

VARIANT_KEYS = {
    "variant",
    "torsion_free",
    "christoffel",
    "skew_consistent",
    "witness",
    "seconds",
    "c_matches_lagrange",
    "ne_matches_lagrange",
    "equals_christoffel",
}
TOP_KEYS = {
    "schema",
    "dof",
    "joints",
    "engine",
    "formulation",
    "polynomials",
    "backend",
    "robot",
    "planar",
    "method",
    "variants",
    "passing",
    "common",
    "exact",
    "tasks",
    "exhaustive",
    "jobs",
    "seconds",
    "certificates",
}


def run(capsys, *args):
    code = main(["verify", "--no-progress", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_table_and_summary(capsys):
    code, out, err = run(capsys, "--dof", "3")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].split()[:2] == ["variant", "skew-consistent"]
    rows = {line.split()[0]: line.split() for line in lines[2:19]}
    assert len(rows) == 17 and rows["0001"][1] == "yes" and rows["0000"][1] == "no"
    assert rows["0000"][2:4] == ["(1,", "1)"]
    # The 17th row: the Christoffel variant, skew-consistent and equal to the Christoffel C (the
    # next-to-last column; the witness column before it has several words).
    assert rows["christoffel"][1] == "yes" and rows["christoffel"][-2] == "yes" and rows["0001"][-2] == "no"
    summary = next(line for line in lines if line.startswith("skew-consistent (Mdot = C* + C*^T): "))
    assert "0001, 1110, christoffel (3 of 17 variants)" in summary and "N = 3" in summary


def test_json_schema(capsys):
    code, out, _ = run(capsys, "--joints", "rrpr", "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) == TOP_KEYS
    assert data["schema"] == "symne-verify/1" and data["dof"] == 4 and data["joints"] == "RRPR"
    assert (
        data["engine"] == "symbolic"
        and data["formulation"] == "world"
        and data["polynomials"] == data["backend"] == "flint"
    )
    assert data["passing"] == ["0001", "1110", "christoffel"] and data["tasks"] == 8 and data["exact"] is None
    assert [v["variant"] for v in data["variants"]] == [format(k, "04b") for k in range(16)] + ["christoffel"]
    for v in data["variants"]:
        assert set(v) == VARIANT_KEYS
        assert v["skew_consistent"] == (v["witness"] is None)
        assert v["christoffel"] == (v["variant"] == "christoffel") == v["equals_christoffel"]
        # Torsion is checked where C* is skew-consistent (per link part): undecided or false elsewhere.
        if v["skew_consistent"]:
            assert v["torsion_free"] is (v["variant"] == "christoffel")
        else:
            assert v["torsion_free"] in (None, False)
        if v["witness"]:
            assert {"entry", "value", "terms", "link", "part"} <= set(v["witness"])
    assert data["common"] == {"mass_matrix_symmetric": True, "mass_matrix_derivative_symmetric": True}


def test_json_exact_engine_states_the_bound(capsys):
    code, out, _ = run(capsys, "--dof", "30", "--engine", "exact", "--trials", "3", "--json")
    data = json.loads(out)
    assert (
        code == 0
        and data["polynomials"] is data["backend"] is None
        and data["passing"] == ["0001", "1110", "christoffel"]
    )
    exact = data["exact"]
    assert exact["trials"] == 3 and len(exact["primes"]) == 3 and exact["degree_bound"] == 8
    assert exact["false_pass_bound"] < 1e-24 and "Schwartz-Zippel" in exact["statement"]
    assert all(v["false_pass_bound"] < 1e-24 for v in data["variants"] if v["skew_consistent"])


def test_robot_run(capsys):
    code, out, _ = run(capsys, "--robot", "puma560", "--engine", "exact", "--json")
    data = json.loads(out)
    assert code == 0 and data["formulation"] == "robot" and data["robot"]["name"] == "puma560"
    assert data["passing"] == ["0001", "1110", "christoffel"]
    assert [v["equals_christoffel"] for v in data["variants"] if v["skew_consistent"]] == [False, False, True]
    assert [v["christoffel"] for v in data["variants"] if v["skew_consistent"]] == [False, False, True]


def test_planar_run_says_degenerate(capsys):
    code, out, _ = run(capsys, "--dof", "3", "--planar")
    assert code == 0 and "17 of 17 variants" in out and "degenerate" in out


def test_certificates_written_and_checked(capsys, tmp_path):
    folder = tmp_path / "certs"
    code, out, _ = run(capsys, "--dof", "2", "--certificates", str(folder), "--json")
    data = json.loads(out)
    assert code == 0 and len(data["certificates"]) == 14
    files = sorted(folder.iterdir())
    assert [p.name for p in files] == [f"certificate-{v['variant']}.json" for v in data["certificates"]]
    code, out, _ = run(capsys, "--check-certificate", str(files[0]))
    assert code == 0 and "certificate holds" in out
    code, out, _ = run(capsys, "--check-certificate", str(files[0]), "--json")
    assert code == 0 and json.loads(out)["holds"] is True
    # A certificate whose stated value is wrong does not hold: exit 1, not a crash.
    cert = json.loads(files[0].read_text())
    cert["value"] = "1/7"
    files[0].write_text(json.dumps(cert))
    code, out, _ = run(capsys, "--check-certificate", str(files[0]))
    assert code == 1 and "does NOT hold" in out


@pytest.mark.parametrize(
    "args, words",
    [
        (["--dof", "0"], "dof: expected a positive number of joints, got 0"),
        (["--dof", "seven"], "'seven' is not a valid integer"),
        (["--joints", "RXR"], "joints: expected letters R (revolute), P (prismatic) and H (helical)"),
        (["--dof", "3", "--joints", "RR"], "does not match"),
        (["--dof", "3", "--robot", "lwr3"], "not both"),
        (["--robot", "no-such-robot"], "no-such-robot"),
        (["--robot", "lwr3", "--formulation", "dh"], "--formulation"),
        (["--robot", "lwr3", "--planar"], "planar: applies to general chains"),
        (["--dof", "3", "--jobs", "0"], "jobs: expected a positive number"),
        (["--dof", "3", "--trials", "0"], "trials: expected a positive number"),
        (["--dof", "3", "--variants", "0002"], "variant: expected four bits"),
        (["--dof", "3", "--formulation", "dh", "--planar"], "planar"),
        ([], "--dof"),
        (["--check-certificate", "missing.json"], "missing.json"),
        (["--check-certificate", "x.json", "--dof", "3"], "--check-certificate"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(capsys, args, words):
    code, out, err = run(capsys, *args)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error:") and words in lines[0]


def test_certificates_option_must_be_a_folder(capsys, tmp_path):
    file = tmp_path / "file"
    file.write_text("x")
    code, _, err = run(capsys, "--dof", "2", "--certificates", str(file))
    assert code == 2 and "not a folder" in err


def test_robot_from_a_file(capsys, tmp_path):
    from symne import load_robot
    from symne.loaders import dump_robot

    path = tmp_path / "arm.toml"
    path.write_text(dump_robot(load_robot("stanford")))
    code, out, _ = run(capsys, "--robot", str(path), "--engine", "exact", "--json")
    data = json.loads(out)
    assert code == 0 and data["joints"] == "RRPRRR" and data["passing"] == ["0001", "1110", "christoffel"]


def test_backend_is_an_alias_of_polynomials(capsys):
    """``--backend`` was the option's name before ``--polynomials``: it still works, with the same report."""
    code, out, _ = run(capsys, "--joints", "RR", "--variants", "0001", "--backend", "sympy", "--json")
    old = json.loads(out)
    code_new, out_new, _ = run(
        capsys, "--joints", "RR", "--variants", "0001", "--polynomials", "sympy", "--json"
    )
    new = json.loads(out_new)
    assert code == code_new == 0 and old["polynomials"] == new["polynomials"] == "sympy"
    assert old["passing"] == new["passing"] == ["0001"]
