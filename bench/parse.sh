#!/usr/bin/env bash
# Parse throughput and peak memory of the readers on a large network.
#
#   bash bench/parse.sh [NODES]      (default 10,000,000)
#
# Writes a chain of NODES nodes (`x, y` per line) and NODES − 1 springs into a scratch
# folder, then times `springnet check` (read, validate, warnings; no run) with
# /usr/bin/time and reports MB/s over both files and the peak resident memory.
set -euo pipefail
nodes=${1:-10000000}
root=$(cd "$(dirname "$0")/.." && pwd)
work=${TMPDIR:-/tmp}/springnet-parse-bench
mkdir -p "$work"
cargo build --release --locked --manifest-path "$root/Cargo.toml" >/dev/null
awk -v n="$nodes" 'BEGIN { for (i = 0; i < n; i++) printf "%d.25, %.6f\n", i, -0.001 * (i % 1000) }' \
  > "$work/nodes.txt"
awk -v n="$nodes" 'BEGIN { for (i = 0; i + 1 < n; i++) printf "%d, %d, 100\n", i, i + 1 }' \
  > "$work/springs.txt"
printf 'nodes = "nodes.txt"\nsprings = "springs.txt"\nfixed = [0]\n[time]\ndt = 0.01\nend = 1\n' \
  > "$work/scenario.toml"
bytes=$(( $(stat -c %s "$work/nodes.txt") + $(stat -c %s "$work/springs.txt") ))
for run in 1 2 3; do
  /usr/bin/time -f "%e %M" -o "$work/time.$run" "$root/target/release/springnet" check "$work/scenario.toml" >/dev/null
done
sort -n "$work"/time.* | sed -n 2p | {
  read -r seconds kib
  awk -v b="$bytes" -v s="$seconds" -v k="$kib" -v n="$nodes" 'BEGIN {
    printf "| nodes | input | median time | throughput | peak memory |\n|---|---|---|---|---|\n"
    printf "| %d | %.0f MB | %.2f s | %.0f MB/s | %.0f MiB (%.0f B per node) |\n", n, b / 1e6, s, b / 1e6 / s, k / 1024, k * 1024 / n
  }'
}
