"""Plant one bug at a time in symne and see which tests catch it (the table in docs/testing.md).

Run from the project root (about 20 minutes on 2 cores)::

    .venv/bin/python -m tests.mutate [NAME ...]

Each mutation replaces one exact piece of source text, runs the test files
that can catch it (hypothesis without shrinking, ``HYPOTHESIS_PROFILE=mutation``),
and restores the file, also on Ctrl-C.  A mutation whose text is not found
(the source changed) is reported, not skipped silently.  Nothing is committed.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Tests whose reference shares no code with symne: the oracles of tests/reference_models.py,
# Pinocchio's URDF parser and ABA plant, the closed-form response of the observer.
INDEPENDENT = (
    "test_lagrangian.py::",
    "test_pinocchio.py::",
    "test_toolbox.py::",
    "test_codegen_numeric.py::test_generated_code_agrees_with_the_lagrangian",
    "test_codegen.py::test_golden_spatial_code_agrees_with_symne_and_the_lagrangian",
    "test_loaders.py::test_arm_with_fixed_offsets_matches_pinocchio",
    "test_control_observer.py::test_no_false_alarm_over_a_10_s_motion_and_residual_is_near_zero",
    "test_control_observer.py::test_fault_free_residual_is_second_order_in_the_sample_period",
    "test_control_observer.py::test_constant_external_torque_is_reached_as_one_minus_exp",
)


def independent_test(test: str) -> bool:
    return test.startswith(INDEPENDENT)


@dataclass(frozen=True)
class Mutation:
    """Replace ``old`` by ``new`` in ``file`` (each ``old`` must occur once; tuples for several edits)."""

    name: str
    what: str
    file: str
    old: str | tuple[str, ...]
    new: str | tuple[str, ...]
    tests: tuple[str, ...]

    def edits(self):
        olds = (self.old,) if isinstance(self.old, str) else self.old
        news = (self.new,) if isinstance(self.new, str) else self.new
        return list(zip(olds, news, strict=True))


CORE = ("test_dynamics.py", "test_lagrangian.py", "test_pinocchio.py", "test_toolbox.py", "test_verify.py")

MUTATIONS = [
    Mutation(
        "variant-bit",
        "a flipped variant bit (TR: which factor of w x (I w) takes qd_a)",
        "symne/recursion.py",
        "    if v.torque == 0:\n",
        "    if v.torque == 1:\n",
        CORE,
    ),
    Mutation(
        "rotor-dropped",
        "the rotor term dropped from the joint force",
        "symne/recursion.py",
        "return f, tau, add(force, mul(link.rotor, qdd_i))",
        "return f, tau, force",
        CORE,
    ),
    Mutation(
        "com-swapped",
        "to_com and next_to_com swapped in the moment equation",
        "symne/recursion.py",
        "        vneg(cross(f, link.to_com)),\n        cross(f_next, link.next_to_com),\n",
        "        vneg(cross(f, link.next_to_com)),\n        cross(f_next, link.to_com),\n",
        CORE,
    ),
    Mutation(
        "urdf-inertial-rpy",
        "URDF inertial rpy ignored",
        "symne/loaders/urdf_loader.py",
        "inertia=Inertia(**moments), rotation=rpy_matrix(rpy), rpy=rpy)",
        "inertia=Inertia(**moments), rotation=rpy_matrix((0.0, 0.0, 0.0)), rpy=(0.0, 0.0, 0.0))",
        ("test_loaders.py", "test_pinocchio.py", "test_cli_robots.py", "test_real_robots.py"),
    ),
    Mutation(
        "float-digits",
        "floats printed with 6 significant digits in generated code",
        "symne/codegen/printers.py",
        "        return repr(float(expr))",
        "        return f'{float(expr):.6g}'",
        ("test_codegen.py", "test_codegen_numeric.py"),
    ),
    Mutation(
        "observer-half-dt",
        "the observer integrating with dt/2 (streaming update and batched run)",
        "symne/control/observer.py",
        (
            "u_list = p.tolist(), beta.tolist(), u.tolist()\n        dt = self.dt\n",
            "steps = self.dt * self._increment(",
        ),
        (
            "u_list = p.tolist(), beta.tolist(), u.tolist()\n        dt = self.dt / 2\n",
            "steps = 0.5 * self.dt * self._increment(",
        ),
        ("test_control_observer.py",),
    ),
    Mutation(
        "dh-a-unrotated",
        "standard DH: a not rotated by theta",
        "symne/link_terms.py",
        "post_p = r.add(r.mm(ct, a), d)",
        "post_p = r.add(a, d)",
        CORE + ("test_builtin_robots.py",),
    ),
    Mutation(
        "inertia-transposed",
        "the inertia rotation transposed (R^T I R)",
        "symne/model.py",
        "        return matmul(matmul(r, self.inertia.matrix()), r.T)",
        "        return matmul(matmul(r.T, self.inertia.matrix()), r)",
        CORE,
    ),
    # Our own.
    Mutation(
        "gravity-sign",
        "gravity with the wrong sign (base acceleration +g)",
        "symne/dynamics.py",
        "return tuple(None if g == 0 else -g for g in robot.gravity)",
        "return tuple(None if g == 0 else g for g in robot.gravity)",
        CORE,
    ),
    Mutation(
        "mdh-a-along-y",
        "modified DH: the offset a along y instead of x",
        "symne/link_terms.py",
        "            return alpha, a, z_axis, ct, d\n",
        "            return alpha, r.vector((0, placement.a, 0)), z_axis, ct, d\n",
        CORE,
    ),
    Mutation(
        "prismatic-com-fixed",
        "a prismatic joint slides the next joint but not the link's centre of mass",
        "symne/link_terms.py",
        "            to_com = vadd(to_com, slide)\n",
        "",
        CORE,
    ),
    Mutation(
        "reflected-g-not-squared",
        "reflected rotor inertia G * J_m instead of G^2 * J_m",
        "symne/model.py",
        "        return self.gear_ratio**2 * self.rotor_inertia",
        "        return abs(self.gear_ratio) * self.rotor_inertia",
        CORE + ("test_builtin_robots.py",),
    ),
]


def run(m: Mutation) -> dict:
    path = ROOT / m.file
    original = path.read_text()
    mutated = original
    for old, new in m.edits():
        if mutated.count(old) != 1:
            return {"name": m.name, "error": f"{m.file}: the text to mutate is not there once (changed?)"}
        mutated = mutated.replace(old, new)
    start = time.time()
    try:
        path.write_text(mutated)
        env = {**os.environ, "HYPOTHESIS_PROFILE": "mutation", "PYTHONDONTWRITEBYTECODE": "1"}
        cmd = [sys.executable, "-m", "pytest", "-q", "-rf", "-p", "no:cacheprovider"]
        cmd += [f"tests/{t}" for t in m.tests]
        out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env).stdout
    finally:
        path.write_text(original)
    failed = sorted(set(re.findall(r"^FAILED tests/(\S+?)(?: - |$)", out, flags=re.M)))
    errors = re.findall(r"^ERROR tests/(\S+)", out, flags=re.M)
    return {"name": m.name, "failed": failed, "errors": errors, "seconds": time.time() - start}


def _by_file(tests) -> str:
    counts: dict[str, int] = {}
    for t in tests:
        name = t.split("::")[0].removeprefix("test_").removesuffix(".py")
        counts[name] = counts.get(name, 0) + 1
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "none"


def table(results) -> str:
    """The markdown table of docs/testing.md: failing tests per file, independent oracles apart."""
    rows = [
        "| mutation | failing tests | against oracles sharing no code with symne | other tests |",
        "|---|---:|---|---|",
    ]
    for m, result in results:
        if "error" in result:
            rows.append(f"| {m.what} | {result['error']} | | |")
            continue
        ind = [t for t in result["failed"] if independent_test(t)]
        other = [t for t in result["failed"] if not independent_test(t)]
        rows.append(
            f"| {m.what} (`{m.name}`) | {len(result['failed'])} | {_by_file(ind)} | {_by_file(other)} |"
        )
    return "\n".join(rows)


def main(names) -> None:
    chosen = [m for m in MUTATIONS if not names or m.name in names]
    results = []
    for m in chosen:
        result = run(m)
        results.append((m, result))
        if "error" in result:
            print(f"{m.name}: {result['error']}")
            continue
        files = sorted({f.split("::")[0] for f in result["failed"]})
        independent = [f for f in result["failed"] if independent_test(f)]
        print(
            f"{m.name}: {len(result['failed'])} failing tests in {', '.join(files) or 'none'}"
            f" ({len(independent)} against independent oracles; {result['seconds']:.0f} s)"
        )
        for f in result["failed"] + [f"ERROR {e}" for e in result["errors"]]:
            print(f"    {f}")
        sys.stdout.flush()
    print()
    print(table(results))


if __name__ == "__main__":
    main(sys.argv[1:])
