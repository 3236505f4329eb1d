"""The Christoffel ``C`` by composite bodies in C: straight-line code against loops across links.

For each robot one C program times, interleaved (every round times every case once), the generated
``coriolis_matrix_christoffel`` in its two forms, both in every package's C: the unrolled composite-body
expressions (the robot's numbers folded in; ``SYMNE_LANE_LOOPS=0``) and the loops over per-link tables
(symne/codegen/composite_loops.py; ``SYMNE_LANE_LOOPS=1``).  Each is compiled three ways:
``-O3 -march=native`` (a C controller's build), the package build's ``-O1 -ffp-contract=off`` (where the
loops' vector clones pick the machine's level at load time), and that with ``-DSYMNE_NO_LANE_CLONES``
(the loops as plain C: what a build without the clones would run if it chose the loops).  The program
checks first that all cases agree (to 1e-12 relative) on a few states.  Run from the project root::

    .venv/bin/python benchmarks/composite_loops_ab.py [--robots random7r,dense7,panda,talos_left]
        [--out benchmarks/results/composite-loops-ab.txt]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from cpu_line import cpu_line  # benchmarks/cpu_line.py

import symne
from symne.bench.chains import random_dh_robot
from symne.cbuild import build_program, run_program
from symne.codegen import generate_package

ROOT = Path(__file__).resolve().parent.parent
FLAGS = {
    "-O3 -march=native": ("-std=c99", "-O3", "-march=native"),
    "-O1 (package build)": ("-std=c99", "-O1", "-ffp-contract=off"),
    "-O1, no clones": ("-std=c99", "-O1", "-ffp-contract=off", "-DSYMNE_NO_LANE_CLONES"),
}

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <time.h>
#define N {n}
void straight(const double *q, const double *qd, double *out);
void loops(const double *q, const double *qd, double *out);
static double now(void) {{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}}
int main(void) {{
    static double q[16][N], qd[16][N], a[N * N], b[N * N];
    void (*f[2])(const double *, const double *, double *) = {{straight, loops}};
    double best[2] = {{1e30, 1e30}}, sink = 0.0, worst = 0.0;
    int s, k, r, c;
    srand(1);
    for (s = 0; s < 16; ++s)
        for (k = 0; k < N; ++k) {{
            q[s][k] = 6.0 * rand() / RAND_MAX - 3.0;
            qd[s][k] = 2.0 * rand() / RAND_MAX - 1.0;
        }}
    for (s = 0; s < 3; ++s) {{
        straight(q[s], qd[s], a); loops(q[s], qd[s], b);
        for (k = 0; k < N * N; ++k) {{
            double d = fabs(a[k] - b[k]) / (1.0 + fabs(a[k]));
            if (d > worst) worst = d;
        }}
    }}
    printf("%.3g\n", worst);
    for (r = 0; r < 41; ++r)
        for (c = 0; c < 2; ++c) {{
            double t = now();
            for (k = 0; k < 4000; ++k) {{
                f[c](q[k & 15], qd[k & 15], a);
                sink += a[k % (N * N)];
            }}
            t = (now() - t) / 4000 * 1e9;
            if (t < best[c]) best[c] = t;
        }}
    printf("%.1f %.1f\n", best[0], best[1]);
    return sink == 0.5;
}}
"""


def load(name: str):
    if name.startswith("random") and name.endswith("r"):
        return random_dh_robot(int(name[len("random") : -1]), seed=0)
    if name == "dense7":
        return symne.load_robot(str(ROOT / "benchmarks" / "data" / "dense7.urdf"))
    from symne.interop.example_robots import ARMS, arm_path

    arm = next(a for a in ARMS if a.name == name)
    return symne.load_robot(arm_path(arm), **arm.options())


def sources(robot, folder: Path) -> list[Path]:
    """The package's C twice, its Christoffel C renamed: straight-line (SYMNE_LANE_LOOPS 0), loops (1)."""
    path = generate_package(
        robot,
        folder / "pkg",
        targets="c",
        routines=["coriolis_matrix_christoffel"],
        representation="composite",
    )
    c = next(path.glob("*_dynamics.c"))
    prefix = c.name[: -len("_dynamics.c")]
    out = []
    for symbol, lane_loops in (("straight", 0), ("loops", 1)):
        text = c.read_text().replace(f"{prefix}_coriolis_matrix_christoffel(", f"{symbol}(")
        text = text.replace(f"{prefix}_coriolis_matrix_christoffel", f"{symbol}_twin")  # _batch, _checked
        text = text.replace(f'#include "{prefix}_dynamics.h"', "#include <stddef.h>")
        out.append(folder / f"{symbol}.c")
        out[-1].write_text(f"#define SYMNE_LANE_LOOPS {lane_loops}\n{text}")
    return out


def measure(name: str) -> dict:
    robot = load(name)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        files = sources(robot, tmp)
        (tmp / "main.c").write_text(HARNESS.format(n=robot.dof))
        row = {"robot": name, "dof": robot.dof}
        for label, flags in FLAGS.items():
            exe = tmp / label.replace(" ", "_").replace(",", "").replace("(", "").replace(")", "") / "run"
            exe.parent.mkdir()
            build_program([tmp / "main.c", *files], exe, flags=flags)
            worst, times = run_program([str(exe)], 600, f"the {name} program").split("\n")[:2]
            straight, loops = map(float, times.split())
            row[label] = {"straight_ns": straight, "loops_ns": loops, "worst_relative": float(worst)}
            assert float(worst) < 1e-12, (name, label, worst)
        return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="random7r,dense7,panda,talos_left")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "composite-loops-ab.txt"))
    args = parser.parse_args()
    start = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    rows = [measure(name) for name in args.robots.split(",")]
    lines = [
        "The Christoffel C by composite bodies in C, straight-line against loops across links; one run on "
        f"{cpu_line()}, {start}",
        "ns per call, best of 41 interleaved rounds of 4000 calls (16 random states cycled); both cases "
        "agree to 1e-12 relative; ratio = straight-line / loops (> 1: the loops are faster)",
        "",
        f"{'robot':<14}{'N':>3}  {'build':<22}{'straight-line':>14}{'loops':>9}{'ratio':>8}",
    ]
    for r in rows:
        for label in FLAGS:
            m = r[label]
            lines.append(
                f"{r['robot']:<14}{r['dof']:>3}  {label:<22}{m['straight_ns']:>14.0f}{m['loops_ns']:>9.0f}"
                f"{m['straight_ns'] / m['loops_ns']:>7.2f}x"
            )
    Path(args.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
