#!/bin/sh
# Reproduce the paper's Sect. V timing comparison (lwr3, N = 7) and the scaling study over N.
#
#   sh benchmarks/run_paper_comparison.sh            # from the project root, with .venv set up
#   PYTHON=python3 sh benchmarks/run_paper_comparison.sh
#
# Writes benchmarks/results/{lwr3,scaling}.{txt,json} and scaling.png.  --raw-c also compiles the raw
# closed form to C however large it is (a plain `symne bench lwr3` times it in NumPy only and takes
# about a minute): expect about 15 minutes for lwr3 (most of it gcc on the raw closed form, twice) and
# 40 minutes for the scaling run on a 2-core machine; run it on a quiet machine, the ratios are only as
# good as the machine's calm.
set -eu
cd "$(dirname "$0")/.."
PY=${PYTHON:-.venv/bin/python}
OUT=benchmarks/results
mkdir -p "$OUT"
lscpu > "$OUT/machine.txt" 2>/dev/null || uname -a > "$OUT/machine.txt"
"$PY" cli.py bench lwr3 --raw-c --json "$OUT/lwr3.json" | tee "$OUT/lwr3.txt"
"$PY" cli.py bench --dof 2-12,20,50 --raw-c --json "$OUT/scaling.json" --plot "$OUT/scaling.png" | tee "$OUT/scaling.txt"
