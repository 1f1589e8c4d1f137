#!/usr/bin/env bash
# The explicit step side by side: springnet (1 and 2 threads) against NVIDIA Warp
# (device="cpu") and Taichi (arch=ti.cpu; spring loop serialised, and with atomics),
# symplectic Euler on the same generated shear sheets, same spring law, positions
# compared before anything is timed.
#
#   bash bench/explicit.sh [--rounds R] [--curve SIDES] [--peers SIDES]   (sheet sides)
#
# Installs NumPy, warp-lang, taichi and matplotlib into bench/.venv, builds springnet in
# release mode, and writes bench/explicit-results.json, a markdown table on stdout and
# docs/explicit-performance.png (M spring updates/s against springs). Runs are
# interleaved (every program once per round) and medians reported.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/bench/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
if ! "$venv/bin/python" -c "import numpy, warp, taichi, matplotlib" 2>/dev/null; then
  "$venv/bin/pip" install --quiet numpy warp-lang taichi matplotlib
fi
cargo build --release --locked --manifest-path "$root/Cargo.toml" >/dev/null
exec "$venv/bin/python" "$root/bench/explicit.py" "$root" "$@"
