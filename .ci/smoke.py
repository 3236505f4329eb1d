"""A smoke test of an installed symne, run by .ci/run on the lowest and newest declared Python.

Run from outside the source tree, with the venv's python, after a plain
``pip install .``: it imports the installed package (not the checkout),
proves the paper's claim for a small chain, and generates, imports and checks
NumPy code.  Exits non-zero, with the reason, on the first failure.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import symne
from symne.codegen import generate_package, import_package
from symne.verify import verify_variants


def main() -> int:
    where = Path(symne.__file__).resolve()
    assert "site-packages" in where.parts, f"imported symne from {where}, not from the install"
    report = verify_variants(4)
    assert report.passing == ["0001", "1110", "christoffel"], report.passing
    robot = symne.load_robot("puma560")
    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-1, 1, size=(2, robot.dof))
    with tempfile.TemporaryDirectory() as tmp:
        generate_package(robot, Path(tmp) / "puma", targets="numpy")
        package = import_package(Path(tmp) / "puma", "_smoke_puma")
        got = package.numpy_backend.coriolis_transpose_qd(q, qd)
    want = symne.coriolis_transpose_qd(robot, q, qd)
    assert np.allclose(got, want, rtol=1e-10, atol=1e-12), (got, want)
    cli = subprocess.run(
        [str(Path(sys.executable).with_name("symne")), "verify", "--dof", "3"], capture_output=True, text=True
    )
    passing = "0001, 1110, christoffel (3 of 17 variants)"
    assert cli.returncode == 0 and passing in cli.stdout, cli.stdout + cli.stderr
    version = sys.version.split()[0]
    print(f"smoke test passed on Python {version}: symne {symne.__version__} from {where.parent}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
