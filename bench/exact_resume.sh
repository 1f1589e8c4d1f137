#!/usr/bin/env bash
# The cost of the exact-resume rule (issue 11): CPU time (user + sys) of a run of the
# generated 224 x 224 shear sheet (default settings: implicit Euler, factorisation reuse
# "auto", so on) with every = 1 and every = 10, for two builds, rounds interleaved.
#
#   bash bench/exact_resume.sh BEFORE_BINARY [ROUNDS] [STEPS]
#
# BEFORE_BINARY is a springnet built before the change; the other is target/release.
set -euo pipefail
before=${1:?give the springnet binary to compare with}
rounds=${2:-3}
steps=${3:-20}
after=$(cd "$(dirname "$0")/.." && pwd)/target/release/springnet
work=$(mktemp -d /tmp/exact-resume-XXXXXX)
trap 'rm -rf "$work"' EXIT
"$after" generate sheet --nx 224 --ny 224 --shear --out "$work/sheet" > /dev/null
t_end=$(python3 -c "print($steps * 0.01)")
cpu() { # binary every -> CPU seconds
    rm -rf "$work/out"
    /usr/bin/time -f "%U %S" -o "$work/time" "$1" run "$work/sheet/scenario.toml" \
        --out "$work/out" --quiet --no-plots --no-energy --t-end "$t_end" --every "$2" > /dev/null
    awk '{print $1 + $2}' "$work/time"
}
declare -A samples
for round in $(seq "$rounds"); do
    for every in 1 10; do
        for build in before after; do
            binary=$before
            [ "$build" = after ] && binary=$after
            samples[$build-$every]+="$(cpu "$binary" "$every") "
        done
    done
    echo "round $round done (load: $(cut -d' ' -f1-3 /proc/loadavg))" >&2
done
median() { printf '%s\n' $1 | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
echo "224x224 sheet, $steps steps, CPU s (user+sys), medians of $rounds rounds"
for every in 1 10; do
    b=$(median "${samples[before-$every]}")
    a=$(median "${samples[after-$every]}")
    echo "every = $every: before $b s, after $a s, after/before $(python3 -c "print(f'{$a/$b:.3f}')")"
    echo "  samples before: ${samples[before-$every]}; after: ${samples[after-$every]}"
done
