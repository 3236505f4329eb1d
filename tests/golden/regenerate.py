"""Regenerate the golden packages under tests/golden/generated (never run by a test).

Usage, from the project root, after an intended change to the generated code::

    python -m tests.golden.regenerate

then review ``git diff tests/golden`` and commit it.  tests/test_codegen.py
compares today's output with these files byte for byte and runs them.
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent
OUT = HERE / "generated"

# name -> (robot name or file, targets).  planar2r is the degenerate (planar)
# case, spatial3 a spatial chain with standard DH, modified DH and a general
# origin, a prismatic joint, rotors and tilted gravity.
GOLDENS = {
    "planar2r": ("planar2r", ("numpy", "c")),
    "spatial3": (str(HERE / "spatial3.toml"), ("numpy",)),
}


def render(name: str) -> dict[str, str]:
    from symne.codegen import render_files

    robot, targets = GOLDENS[name]
    # A robot file is recorded relative to the package, so the files do not depend on the checkout's path.
    return render_files(robot, targets=targets, package_dir=OUT / name)


def main() -> None:
    from symne.codegen.output import write_package

    for name in GOLDENS:
        path = write_package(render(name), OUT / name)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
