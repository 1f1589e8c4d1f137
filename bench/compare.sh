#!/usr/bin/env bash
# springnet against the tools people use today, on the same machine.
#
#   bash bench/compare.sh [SIZES...]     (node counts; default 100 400 1600 6400 25600 100000 500000)
#
# Installs NumPy and SciPy into bench/.venv (its own virtual environment), builds
# springnet in release mode, and prints a markdown table: springnet's time per implicit
# step (median of 3 runs), Newton iterations and peak memory, the same steps in the two
# peers under bench/peers/, and the ratios. Peers whose step would take over 60 s are
# skipped. Before it compares times it checks that every peer ends where springnet does
# (max position difference < 1e-8 m).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/bench/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet numpy scipy
fi
cargo build --release --locked --manifest-path "$root/Cargo.toml" >/dev/null
exec "$venv/bin/python" "$root/bench/compare.py" "$root" "$@"
