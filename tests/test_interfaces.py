"""The explicit interfaces: every concrete verify algebra and dynamics backend satisfies its Protocol.

``isinstance`` against a ``runtime_checkable`` Protocol only asks that the names
exist; the signature check below also holds the parameters to the Protocol's
(same names in the same order, anything extra optional), so neither side can
drift without a test failing.
"""

from __future__ import annotations

import ast
import inspect
from fractions import Fraction
from pathlib import Path

import pytest

import symne
from symne.compiled import CompiledDynamics
from symne.control.backends import BACKEND_FUNCTIONS, DynamicsBackend, LibraryDynamics
from symne.verify.algebras import Algebra, PolyAlgebra, RationalAlgebra, Var
from symne.verify.degrees import DegreeAlgebra
from symne.verify.prime_field import PrimeFieldAlgebra

ROOT = Path(__file__).resolve().parents[1]


def protocol_methods(protocol) -> dict[str, inspect.Signature]:
    return {
        name: inspect.signature(member)
        for name, member in vars(protocol).items()
        if not name.startswith("_") and callable(member)
    }


def parameters(sig: inspect.Signature) -> list[inspect.Parameter]:
    return [p for p in sig.parameters.values() if p.name != "self"]


def signature_problems(name: str, wanted: inspect.Signature, got: list[inspect.Parameter]) -> list[str]:
    """Why a function with parameters ``got`` cannot be called as the Protocol's ``wanted``."""
    want = parameters(wanted)
    names = [p.name for p in got[: len(want)]]
    problems = []
    if names != [p.name for p in want]:
        problems.append(f"{name}: parameters {names}, the protocol has {[p.name for p in want]}")
    for p in got[len(want) :]:
        if p.default is inspect.Parameter.empty and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            problems.append(f"{name}: extra parameter {p.name} without a default")
    for w, g in zip(want, got, strict=False):
        if w.default is not inspect.Parameter.empty and g.default != w.default:
            problems.append(f"{name}: {g.name} defaults to {g.default!r}, the protocol to {w.default!r}")
    return problems


def conformance_problems(obj, protocol) -> list[str]:
    problems = []
    for name, wanted in protocol_methods(protocol).items():
        member = getattr(obj, name, None)
        if not callable(member):
            problems.append(f"{name}: missing")
            continue
        problems += signature_problems(name, wanted, parameters(inspect.signature(member)))
    return problems


# --- verify algebras ----------------------------------------------------------------------------------

VARIABLES = [Var("a"), Var("c1", "cos", "1"), Var("s1", "sin", "1")]


def _algebras():
    yield "PolyAlgebra(flint)", PolyAlgebra(VARIABLES, library="flint", rational=True)
    yield "PolyAlgebra(sympy)", PolyAlgebra(VARIABLES, library="sympy", rational=True)
    yield (
        "RationalAlgebra",
        RationalAlgebra({"a": Fraction(1, 3), "c1": Fraction(3, 5), "s1": Fraction(4, 5)}),
    )
    yield "PrimeFieldAlgebra", PrimeFieldAlgebra(trials=2)
    yield "DegreeAlgebra", DegreeAlgebra(VARIABLES)


@pytest.mark.parametrize("label, alg", list(_algebras()), ids=lambda x: x if isinstance(x, str) else "")
def test_each_verify_algebra_satisfies_the_algebra_protocol(label, alg):
    assert isinstance(alg, Algebra), label
    assert conformance_problems(alg, Algebra) == []
    assert isinstance(alg.kind, str)
    # The const rule they share: None for 0, an int for 1, and the algebra's own scalar for 1/2.
    assert alg.const(0) is None and alg.const(1) == 1 and type(alg.const(1)) is int
    assert alg.const(Fraction(1, 2)) is not None and type(alg.const(Fraction(1, 2))) is not int
    assert set(alg.values(VARIABLES)) == {"a", "c1", "s1"}


def test_the_protocol_check_sees_a_drifted_signature():
    """The check itself can fail: a renamed parameter and a missing method are both named."""

    class Drifted(DegreeAlgebra):
        def matvec(self, m, w, transposed=False):  # 'w', not 'v'
            return super().matvec(m, w, transposed)

        judge_vector = None

    problems = conformance_problems(Drifted(VARIABLES), Algebra)
    assert any(p.startswith("matvec: parameters") for p in problems)
    assert "judge_vector: missing" in problems


# --- dynamics backends --------------------------------------------------------------------------------


def test_backend_functions_are_the_protocols():
    assert tuple(protocol_methods(DynamicsBackend)) == BACKEND_FUNCTIONS


def test_the_library_dynamics_satisfies_the_dynamics_backend_protocol():
    lib = LibraryDynamics(symne.load_robot("planar2r"))
    assert isinstance(lib, DynamicsBackend)
    assert conformance_problems(lib, DynamicsBackend) == []


def test_the_compiled_dynamics_class_satisfies_the_dynamics_backend_protocol():
    assert issubclass(CompiledDynamics, DynamicsBackend)
    assert conformance_problems(CompiledDynamics, DynamicsBackend) == []


def test_the_generated_numpy_module_satisfies_the_dynamics_backend_protocol():
    from generated.lwr3 import numpy_backend

    assert isinstance(numpy_backend, DynamicsBackend)
    assert conformance_problems(numpy_backend, DynamicsBackend) == []


@pytest.mark.parametrize("module", ["numpy_backend", "c_backend"])
def test_the_generated_modules_define_the_protocols_functions(module):
    """Read from the committed source (importing ``c_backend`` would build its extension)."""
    tree = ast.parse((ROOT / "generated" / "lwr3" / f"{module}.py").read_text())
    functions = {node.name: node for node in tree.body if isinstance(node, ast.FunctionDef)}
    problems = []
    for name, wanted in protocol_methods(DynamicsBackend).items():
        if name not in functions:
            problems.append(f"{name}: missing")
            continue
        args = functions[name].args
        got = [inspect.Parameter(a.arg, inspect.Parameter.POSITIONAL_OR_KEYWORD) for a in args.args]
        problems += signature_problems(name, wanted, got)
    assert problems == []
