"""Generated code must be the same bytes on every machine, whatever BLAS kernel NumPy picks.

NumPy's ``@`` hands even a 3x3 product to OpenBLAS, which chooses its kernel by the CPU
(``Haswell`` on an AMD EPYC, ``SkylakeX`` on an Intel Xeon, ...); the kernels sum in other
orders and with fused multiply-adds, so a robot's constants came out with other last digits
and the golden package of a spatial robot failed on one machine and passed on the other.
OpenBLAS lets ``OPENBLAS_CORETYPE`` force a kernel: these tests build the same things under two
kernels that every x86-64 CPU with AVX2 runs, and require the same bits.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from symne.transforms import matmul, norm

TESTS = Path(__file__).parent
ROOT = TESTS.parent
URDF = TESTS / "data" / "arm_fixed_offsets.urdf"

# A digest of what becomes the digits of generated code: the golden spatial robot's whole
# package, and the loaded URDF arm (rotated frames, fixed joints lumped) with its link constants.
_SCRIPT = f"""
import hashlib, sys
sys.path.insert(0, {str(TESTS)!r})
from golden.regenerate import render
import symne
from symne.link_terms import joint_constants
files = render("spatial3")
digest = hashlib.sha256()
for name in sorted(files):
    digest.update(files[name].encode())
robot = symne.load_robot({str(URDF)!r})
digest.update(robot.fingerprint().encode())
for constants in joint_constants(robot):
    digest.update(repr(constants).encode())
print(digest.hexdigest())
"""


def _uses_openblas() -> bool:
    info = getattr(np.__config__, "CONFIG", {})  # NumPy >= 1.25 says which BLAS it was built with
    return "openblas" in str(info.get("Build Dependencies", {}).get("blas", {})).lower()


def _has_avx2() -> bool:
    try:
        return " avx2" in Path("/proc/cpuinfo").read_text()
    except OSError:  # pragma: no cover - not Linux
        return False


def _digest(coretype: str) -> str:
    env = dict(os.environ, OPENBLAS_CORETYPE=coretype, PYTHONHASHSEED="0")
    run = subprocess.run(
        [sys.executable, "-c", _SCRIPT], env=env, cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stderr
    return run.stdout.strip()


@pytest.mark.skipif(
    platform.machine() not in ("x86_64", "AMD64") or not _has_avx2() or not _uses_openblas(),
    reason="needs NumPy on OpenBLAS on an x86-64 CPU with AVX2 (two kernels to compare)",
)
def test_generated_bytes_and_loaded_constants_do_not_depend_on_the_blas_kernel():
    assert _digest("Prescott") == _digest("Haswell")


def test_matmul_is_numpys_product_to_rounding_and_sums_in_index_order():
    rng = np.random.default_rng(5)
    a, b, v = rng.normal(size=(3, 3)), rng.normal(size=(3, 4)), rng.normal(size=3)
    np.testing.assert_allclose(matmul(a, b), a @ b, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(matmul(a, v), a @ v, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(matmul(v, a), v @ a, rtol=1e-14, atol=1e-15)
    assert matmul(v, v) == (v[0] * v[0] + v[1] * v[1]) + v[2] * v[2]
    assert norm(v) == float(np.sqrt((v[0] * v[0] + v[1] * v[1]) + v[2] * v[2]))
    assert matmul(a, b).shape == (3, 4) and matmul(a, v).shape == (3,) and np.ndim(matmul(v, v)) == 0
    with pytest.raises(ValueError, match="do not chain"):
        matmul(a, rng.normal(size=(4, 2)))
