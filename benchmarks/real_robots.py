"""The real-robot table: every arm of symne.interop.example_robots, end to end from the CLI.

For each arm: load it (base/tip as listed), count what was merged and ignored,
compare M, g, c, C^T qd and inverse dynamics with Pinocchio's reduced model,
run ``symne verify --robot`` and ``symne codegen --target numpy`` in fresh
processes (wall time and peak resident memory from wait4), import the
generated package and compare its M and C^T qd with the library.

    python benchmarks/real_robots.py [--out benchmarks/results/real_robots.json] [--codegen-timeout 300]

Writes the JSON results and a Markdown table beside them (``.md``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import symne
from symne.interop.example_robots import ARMS, arm_path
from symne.interop.pinocchio import dynamics_errors, reduced_urdf_model

# Runs symne and prints its own peak resident memory (VmHWM: this program only, not the parent
# it was forked from, which wait4's ru_maxrss would count).
_PEAK = (
    "import sys, atexit\n"
    "def peak():\n"
    "    for line in open('/proc/self/status'):\n"
    "        if line.startswith('VmHWM:'):\n"
    "            sys.stderr.write('PEAK_KIB ' + line.split()[1] + '\\n')\n"
    "atexit.register(peak)\n"
    "from symne.cli import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def _timed(argv, timeout=None):
    """(wall s, peak RSS MiB, exit code or "timeout", stdout) of ``symne ARGV`` in a fresh process."""
    import threading

    start = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-c", _PEAK, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    killer = threading.Timer(timeout, proc.kill) if timeout else None
    if killer:
        killer.start()
    out, err = proc.communicate()
    if killer:
        killer.cancel()
    seconds = time.perf_counter() - start
    peaks = [line.split()[1] for line in err.splitlines() if line.startswith("PEAK_KIB ")]
    peak = round(int(peaks[-1]) / 1024) if peaks else None  # None: stopped before it could say
    code = proc.returncode
    return seconds, peak, ("timeout" if code == -9 else code), out


def measure(arm, codegen_timeout):
    path = arm_path(arm)
    options = arm.options()
    robot = symne.load_robot(path, **options)
    cli = [str(path)]
    for flag in ("tip", "base"):
        if options[flag]:
            cli += [f"--{flag}", options[flag]]
    errors = dynamics_errors(robot, reduced_urdf_model(path, robot, arm.lock), samples=5, seed=1)
    row = {
        "name": arm.name,
        "file": arm.file,
        "what": arm.what,
        "tip": arm.tip,
        "base": arm.base,
        "dof": robot.dof,
        "joints": robot.joint_types,
        "merged_fixed": sum(1 for n in robot.notes if n.endswith("fixed joint")),
        "merged_locked": sum(1 for n in robot.notes if "locked at" in n),
        "ignored_branches": sum(1 for n in robot.notes if n.endswith("ignored (moving, on the fixed base)")),
        "pinocchio_max_rel_error": max(errors.values()),
        "pinocchio_errors": errors,
    }
    seconds, peak, code, out = _timed(["verify", "--robot", *cli, "--json", "--no-progress"])
    row["verify_seconds"], row["verify_peak_mib"] = round(seconds, 2), peak
    report = json.loads(out) if code == 0 else None
    row["verify_passing"] = report["passing"] if report else f"exit {code}"
    row["verify_proof"] = sorted({v.get("proof", "") for v in report["variants"]}) if report else None
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / arm.name
        seconds, peak, code, _ = _timed(
            ["codegen", *cli, "--target", "numpy", "--out", str(out), "-q"], codegen_timeout
        )
        row["codegen_seconds"], row["codegen_peak_mib"] = round(seconds, 1), peak
        row["codegen"] = (
            "ok"
            if code == 0
            else (f"stopped after {codegen_timeout:g} s" if code == "timeout" else f"exit {code}")
        )
        if row["codegen"] == "ok":
            from symne.codegen.package import import_package

            package = import_package(out, f"real_{arm.name}")
            rng = np.random.default_rng(5)
            q, qd = rng.uniform(-1, 1, (2, robot.dof))
            gen = package.numpy_backend
            row["generated_max_rel_error"] = max(
                float(np.max(np.abs(gen.mass_matrix(q) - symne.mass_matrix(robot, q)))),
                float(
                    np.max(
                        np.abs(gen.coriolis_transpose_qd(q, qd) - symne.coriolis_transpose_qd(robot, q, qd))
                    )
                ),
            )
    return row


def table(rows) -> str:
    lines = [
        "| robot | kind | DOF | joints | merged (fixed / locked) | ignored on base "
        "| max rel. error vs Pinocchio | verify passing | verify time | verify peak | codegen (numpy) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        passing = (
            ", ".join(r["verify_passing"]) if isinstance(r["verify_passing"], list) else r["verify_passing"]
        )
        peak = f"{r['verify_peak_mib']:.0f} MiB" if r["verify_peak_mib"] else "-"
        codegen = f"{r['codegen_seconds']} s" if r["codegen"] == "ok" else r["codegen"]
        lines.append(
            f"| {r['name']} | {r['what']} | {r['dof']} | {r['joints']} | {r['merged_fixed']} / "
            f"{r['merged_locked']} | {r['ignored_branches']} | {r['pinocchio_max_rel_error']:.1e} "
            f"| {passing} | {r['verify_seconds']} s | {peak} | {codegen} |"
        )
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="benchmarks/results/real_robots.json")
    parser.add_argument("--codegen-timeout", type=float, default=300.0)
    parser.add_argument("--only", nargs="*", help="Arm names (default: all).")
    args = parser.parse_args()
    rows = []
    out = Path(args.out)
    for arm in ARMS:
        if args.only and arm.name not in args.only:
            continue
        print(f"{arm.name} ...", file=sys.stderr, flush=True)
        rows.append(measure(arm, args.codegen_timeout))
        out.with_suffix(".partial.json").write_text(json.dumps(rows, indent=2) + "\n")  # survives a crash
    system = f"{platform.system()}, Python {platform.python_version()}"
    machine = f"{platform.machine()}, {os.cpu_count()} cores, {system}"
    result = {"machine": machine, "symne": symne.__version__, "codegen_timeout_s": args.codegen_timeout}
    result["rows"] = rows
    out.with_suffix(".partial.json").unlink(missing_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    out.with_suffix(".md").write_text(f"Machine: {machine} (shared, noisy).\n\n" + table(rows))
    print(table(rows))


if __name__ == "__main__":
    main()
