#!/usr/bin/env bash
# Start-up of an explicit run, and `springnet info`, on a shear sheet (default 355²:
# 126,025 nodes, 501,972 springs).
#
#   bash bench/startup.sh [--binary BIN]... [--side 355] [--rounds 5] [--steps 201]
#                         [--threads 1] [--overwrite]
#
# Start-up is the whole process's time less its steps' time: with T(N) the time of a
# whole `springnet run SHEET --method symplectic-euler --dt 1e-3 --t-end N·dt --every 1e9
# --no-energy --no-plots -q --force` process (so two frames, summary.json twice), one
# step costs p = (T(steps) − T(1)) / (steps − 1) and the start-up is S = T(1) − p: reading,
# checks, the fingerprint, the stability check, set-up, the two frames and the summaries.
# Its share of a 1,000-step run is S / (S + 1000 p). Wall and CPU (user + system of the
# child) are both reported. Each output folder is fresh (removed before the run, untimed),
# or with --overwrite the previous run's folder, which springnet reads before replacing.
# Every binary runs once per round (interleaved); medians over the rounds, and with several
# binaries the median of the per-round start-up ratios. `info` is timed in each round too.
# Needs only python3. STARTUP_BENCH_DIR (default the temp dir) holds the sheet and folders.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cargo build --release --locked --manifest-path "$root/Cargo.toml" >/dev/null
exec python3 "$root/bench/startup.py" "$root" "$@"
