"""Codegen targets and routines as data: a toy target registered in the test, routine subsets, the catalogue.

The toy target is pure Python on the ``math`` module (SymPy's ``PythonCodePrinter``, 1-based slots read
through a shifted list, its own template directory).  It is generated, imported and compared with the
generated NumPy backend on random states: a target registered from outside symne works end to end.
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest
from conftest import random_robot
from golden.regenerate import OUT as GOLDEN
from golden.regenerate import render as render_golden
from sympy.printing.pycode import PythonCodePrinter

import symne
from symne.codegen import CodegenError, generate_package, import_package, render_files
from symne.codegen.printers import _SlotMixin
from symne.codegen.render import TARGETS
from symne.codegen.routines import (
    CATALOGUE,
    OUTPUT_SHAPES,
    ROUTINE_NAMES,
    Derivation,
    _spec,
    catalogue,
)
from symne.codegen.targets import Target, register_target, target_names, unregister_target
from symne.codegen.terms import SymbolicDynamics

TOY_TEMPLATE = '''\
"""{{ meta.robot }} in plain Python ({{ toy_dof }} joints): toy target of tests/test_codegen_targets.py."""

import math


class _OneBased:
    def __init__(self, values):
        self.values = list(values)

    def __getitem__(self, i):
        return self.values[i - 1]
{% for r in routines %}


def {{ r.name }}({{ r.argument_names|join(", ") }}):
{% if r.alias %}
    return {{ r.alias }}({{ r.argument_names|join(", ") }})
{% else %}
{% for a in r.argument_names %}
    {{ a }} = _OneBased({{ a }})
{% endfor %}
{% for name, code in r.toy.temporaries %}
    {{ name }} = {{ code }}
{% endfor %}
    return [{% for code in r.toy.results %}{{ code }}, {% endfor %}]
{% endif %}
{% endfor %}
'''


class ToyPrinter(_SlotMixin, PythonCodePrinter):
    """Scalar Python over the ``math`` module."""


def _toy_view(routine, printer, dof):
    return {
        "temporaries": [(t.name, printer.doprint(e)) for t, e in routine.temporaries],
        "results": [printer.doprint(e) for e in routine.results],
    }


@pytest.fixture
def toy(tmp_path):
    templates = tmp_path / "toy_templates"
    templates.mkdir()
    (templates / "toy.py.j2").write_text(TOY_TEMPLATE)
    seen = []

    def package_view(meta, routines, robot):
        seen.append(robot)
        return {"toy_dof": robot.dof}

    register_target(
        Target(
            name="toy",
            files=(("toy.py.j2", "{prefix}_toy.py"),),
            printer=ToyPrinter,
            slot="{name}[{i1}]",
            routine_view=_toy_view,
            package_view=package_view,
            template_dir=templates,
        )
    )
    try:
        yield seen
    finally:
        unregister_target("toy")
    assert "toy" not in target_names()


def _load(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_registered_toy_target_is_generated_and_gives_the_numpy_backends_numbers(toy, tmp_path):
    robot = symne.load_robot("puma560")
    out = generate_package(robot, tmp_path / "pkg", targets="toy,numpy")
    assert (out / "puma560_toy.py").is_file() and toy == [robot]
    package = import_package(out, "_toy_target_package")
    assert package.GENERATED_WITH["targets"] == ("numpy", "toy")  # registration order, however asked
    assert package._BACKENDS == ("numpy_backend",)  # the toy target has no Python backend module
    plain = _load(out / "puma560_toy.py", "_toy_target_module")
    rng = np.random.default_rng(7)
    for _ in range(5):
        state = {a: rng.uniform(-2, 2, robot.dof) for a in ("q", "qd", "qdd", "qd_r", "qdd_r")}
        for spec in CATALOGUE:
            args = [state[a] for a in spec.arguments]
            want = getattr(package.numpy_backend, spec.name)(*args).ravel()
            got = np.array(getattr(plain, spec.name)(*[list(a) for a in args]))
            assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(want).max())), spec.name
    assert math.isfinite(plain.mass_matrix([0.1] * robot.dof)[0])


def test_a_registered_target_leaves_the_built_in_bytes_alone(toy):
    """With the toy target registered, planar2r (numpy and c) is still the golden package, byte for byte."""
    assert "toy" in target_names()
    files = render_golden("planar2r")
    for name, text in files.items():
        assert text.encode() == (GOLDEN / "planar2r" / name).read_bytes(), name


def test_the_registry_refuses_duplicates_and_names_unknown_targets(toy):
    with pytest.raises(ValueError, match="registered already"):
        register_target(Target("c", (), ToyPrinter, "{name}[{i}]", _toy_view))
    with pytest.raises(ValueError, match="built in"):
        unregister_target("numpy")
    with pytest.raises(CodegenError, match="target: unknown target 'rust': expected numpy or c or toy"):
        render_files("planar2r", targets="rust")
    assert TARGETS == ("numpy", "c")  # the default stays the built-in targets


def test_a_package_of_chosen_routines_holds_them_and_what_they_call(tmp_path):
    out = generate_package(
        "planar2r",
        tmp_path / "p",
        targets="numpy",
        routines=["passivity_torque", "coriolis_vector_christoffel"],
    )
    package = import_package(out, "_chosen_routines_package")
    # catalogue order; the alias brings the routine it calls
    assert package.FUNCTIONS == ("coriolis_vector", "coriolis_vector_christoffel", "passivity_torque")
    with pytest.raises(CodegenError, match="routines: unknown routine 'mass'"):
        generate_package("planar2r", tmp_path / "q", routines=["mass"])
    assert not (tmp_path / "q").exists()


def test_looped_routines_print_for_the_built_in_targets_only(toy, tmp_path):
    """A looped routine arrives printed for numpy and c; a registered target that cannot print it says so."""
    with pytest.raises(symne.SymneError, match="target 'toy': mass_matrix is in the looped representation"):
        render_files("planar2r", targets="toy", routines=["mass_matrix"], representation="looped")
    out = generate_package(
        "planar2r",
        tmp_path / "p",
        targets="numpy",
        routines=["coriolis_vector_christoffel"],
        representation="looped",
    )
    package = import_package(out, "_looped_chosen_routines")
    assert package.FUNCTIONS == ("coriolis_vector", "coriolis_vector_christoffel")
    robot, q, qd = symne.load_robot("planar2r"), np.array([0.3, -1.1]), np.array([0.7, 0.2])
    want = symne.coriolis_vector(robot, q, qd)
    assert np.allclose(package.numpy_backend.coriolis_vector_christoffel(q, qd), want, rtol=1e-12, atol=1e-12)


def test_targets_may_be_chosen_from_the_derived_routines(tmp_path):
    seen = []

    def choose(routines):
        seen.append([r.name for r in routines])
        return ["numpy"] if max(r.ops_after_cse for r in routines) > 10 else ["numpy", "c"]

    files = render_files("planar2r", targets=choose, routines=["mass_matrix"])
    assert seen == [["mass_matrix"]]
    assert sorted(files) == ["__init__.py", "numpy_backend.py"]


def test_the_closed_form_limit_applies_only_to_the_routines_it_changes():
    robot = random_robot(np.random.default_rng(3), 8)
    with pytest.raises(CodegenError, match="christoffel: the closed form"):
        render_files(robot, christoffel="closed-form", routines=["coriolis_matrix_christoffel"])
    files = render_files(robot, christoffel="closed-form", routines=["momentum"], targets="numpy")
    assert "def momentum(" in files["numpy_backend.py"]


@pytest.mark.parametrize("route", ["recursion", "closed-form"])
def test_every_routine_derives_its_own_outputs_in_its_shape(route):
    """One registration per routine: each spec has its derivation (or calls another), of its output's size."""
    robot = symne.load_robot("planar2r")
    derivation = Derivation(SymbolicDynamics(robot))
    specs = catalogue(route)
    assert tuple(s.name for s in specs) == ROUTINE_NAMES
    for spec in specs:
        assert (spec.derive is None) != (spec.alias is None), spec.name
        if spec.alias is None:
            size = math.prod(OUTPUT_SHAPES[spec.output](robot.dof))
            assert len(spec.derive(derivation)) == size, spec.name
    with pytest.raises(ValueError, match="exactly one of a derivation and an alias"):
        _spec("nothing", "", "", ["q"], "vector", "", "NE*")


def test_the_package_build_flags_come_from_cbuild(monkeypatch):
    """build.py stays standalone: symne.cbuild's flags are written into it when it is generated."""
    from symne import cbuild

    assert (
        'COMPILE_ARGS = ("-std=c99", "-O1", "-g0", "-ffp-contract=off")'
        in render_golden("planar2r")["build.py"]
    )
    monkeypatch.setattr(cbuild, "PACKAGE_BUILD", ("-std=c99", "-O2"))
    assert 'COMPILE_ARGS = ("-std=c99", "-O2")\n' in render_files("planar2r", targets="c")["build.py"]
