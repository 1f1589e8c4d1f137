#!/usr/bin/env bash
# The cost of the energy reference (the static equilibrium of the energy figures) on the
# generated networks at the README's sizes: each default `springnet run` (plots on) timed
# with and without `--no-energy`, interleaved round by round, CPU time (user + sys) from
# /usr/bin/time. The share is (with − without) / with, medians over the rounds: an upper
# bound on the reference's own cost, since `--no-energy` also skips energy.csv and its plot.
#   bash bench/reference.sh [ROUNDS]      (default 5; SPRINGNET=BINARY to time another build)
set -euo pipefail
rounds=${1:-5}
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
if [ -z "${SPRINGNET:-}" ]; then cargo build --release --locked --quiet; fi
bin="${SPRINGNET:-$root/target/release/springnet}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$bin" generate sheet --nx 100 --ny 100 --out "$work/sheet100" >/dev/null
"$bin" generate sheet --nx 100 --ny 100 --shear --out "$work/shear100" >/dev/null
"$bin" generate cloth --nx 50 --ny 50 --out "$work/cloth50" >/dev/null
"$bin" generate lattice --nx 10 --ny 10 --nz 10 --out "$work/lattice10" >/dev/null
networks=(sheet100 shear100 cloth50 lattice10)
: >"$work/times"
for round in $(seq "$rounds"); do
    for n in "${networks[@]}"; do
        for energy in with without; do
            flag=""
            [ "$energy" = without ] && flag="--no-energy"
            /usr/bin/time -f "$n $energy %U %S %e" -a -o "$work/times" \
                "$bin" run "$work/$n/scenario.toml" $flag --quiet --force \
                --out "$work/out-$n-$energy" >"$work/stdout-$n-$energy"
        done
    done
done
for n in "${networks[@]}"; do
    echo "$n: $(grep 'energy:' "$work/stdout-$n-with" | head -1 | sed 's/^ *//')"
done
python3 - "$work/times" <<'PY'
import statistics, sys
rows = [line.split() for line in open(sys.argv[1]) if line.strip()]
cpu, wall = {}, {}
for n, energy, user, system, elapsed in rows:
    cpu.setdefault((n, energy), []).append(float(user) + float(system))
    wall.setdefault((n, energy), []).append(float(elapsed))
print(f"{'network':10} {'CPU with':>9} {'CPU without':>12} {'share':>6} {'wall with':>10} {'wall without':>13}")
for n in dict.fromkeys(k[0] for k in cpu):
    w, wo = statistics.median(cpu[(n, 'with')]), statistics.median(cpu[(n, 'without')])
    ww, wwo = statistics.median(wall[(n, 'with')]), statistics.median(wall[(n, 'without')])
    print(f"{n:10} {w:8.3f}s {wo:11.3f}s {100 * (w - wo) / w:5.1f}% {ww:9.3f}s {wwo:12.3f}s")
PY
