#!/usr/bin/env bash
# Per-spring cost of the explicit step from 1e4 to 4e6 springs, on 1 and 2 threads: whole
# `springnet run` processes (symplectic Euler, shear sheets, `--every` 1e9, no energy
# file, no plots), RAYON_NUM_THREADS=1 and 2, per step = (T(N) − T(N/5)) / (0.8 N) so that
# reading and set-up cancel, every case once per round, medians over the rounds; beside
# it the same difference of the time loop's own wall time (summary.json), which the
# start-up's variation does not reach.
#
#   bash bench/explicit_scaling.sh [--rounds R] [--sides 50,71,...] [--budget SECONDS]
#                                  [--target SECONDS] [--binary PATH]
#
# Defaults: 5 rounds, sheets 50² … 1000², N sized for 2 s of stepping at 150 M springs/s,
# and no round started that would end after 600 s (about 5 min on a quiet 2-core
# machine). Prints a markdown table and writes bench/explicit-scaling.json and
# docs/explicit-scaling.png. Uses bench/.venv (NumPy and matplotlib, installed there
# when missing).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/bench/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
if ! "$venv/bin/python" -c "import numpy, matplotlib" 2>/dev/null; then
  "$venv/bin/pip" install --quiet numpy matplotlib
fi
cargo build --release --locked --manifest-path "$root/Cargo.toml" >/dev/null
cd "$root/bench"
exec "$venv/bin/python" "$root/bench/explicit_scaling.py" "$root" "$@"
