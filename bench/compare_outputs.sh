#!/usr/bin/env bash
# Runs the same cases with two springnet binaries and compares every output file.
#
#   bash bench/compare_outputs.sh BASE_BIN NEW_BIN [WORK_DIR]
#
# Cases: homework (a) and (b) with several methods and output options, a flags-only run, a
# generated 40 × 40 shear sheet (3 steps), compare, info, check, plot, a misspelled key and an
# overwrite refusal. Files are compared with `cmp`; where bytes differ, summary.json,
# compare.csv/json and the captured stdout/stderr are compared again with the wall-clock values
# and the output folder's path masked. Exit status 0 when nothing else differs.
set -u
base_bin=$(realpath "$1"); new_bin=$(realpath "$2"); work=${3:-$(mktemp -d)}
repo=$(cd "$(dirname "$0")/.." && pwd)
inputs=$work/inputs
rm -rf "$inputs"; mkdir -p "$inputs"
cp -r "$repo"/examples/homework-a "$repo"/examples/homework-b "$inputs"/
"$base_bin" generate sheet --nx 40 --ny 40 --shear --out "$inputs/sheet" > /dev/null
mkdir -p "$inputs/bad"; cp "$inputs"/homework-a/*.txt "$inputs/bad/"
printf 'nodes = "nodes.txt"\nsprings = "springs.txt"\n[time]\ndt = 0.1\nend = 1\n[integrator]\nmethod = "newmark"\nbetaa = 0.3\n' > "$inputs/bad/scenario.toml"

cases() {
  local bin=$1 root=$2 E=$inputs
  rm -rf "$root"; mkdir -p "$root"
  run() { local name=$1; shift; "$bin" "$@" --out "$root/$name" -q > "$root/$name.stdout" 2> "$root/$name.stderr"; echo $? > "$root/$name.rc"; }
  run a-default run $E/homework-a/scenario.toml
  run b-default run $E/homework-b/scenario.toml
  run b-newmark run $E/homework-b/scenario.toml --method newmark
  run b-verlet run $E/homework-b/scenario.toml --method verlet --dt 0.01
  run b-static run $E/homework-b/scenario.toml --method static
  run b-symp-vtk run $E/homework-b/scenario.toml --method symplectic-euler --dt 0.01 --t-end 5 --vtk --animate
  run b-cg run $E/homework-b/scenario.toml --linear-solver cg --every 3 --damping 0.1
  run a-npy run $E/homework-a/scenario.toml --format npy --output-nodes 1 --no-plots
  run flags run --nodes $E/homework-a/nodes.txt --springs $E/homework-a/springs.txt --fixed 0,2 --dt 0.1 --t-end 10 --mass 2
  run sheet run $E/sheet/scenario.toml --t-end 0.03
  "$bin" compare $E/homework-b/scenario.toml --methods implicit-euler,newmark,verlet --dt 0.1,0.1,0.01 --t-end 10 --out "$root/compare" > "$root/compare.stdout" 2> "$root/compare.stderr"; echo $? > "$root/compare.rc"
  "$bin" info $E/homework-b/scenario.toml > "$root/info.stdout" 2>&1
  "$bin" info $E/homework-b/scenario.toml --json > "$root/info-json.stdout" 2>&1
  "$bin" check $E/homework-b/scenario.toml 2>&1 | sed 's/read in .*//' > "$root/check.stdout"
  "$bin" plot "$root/b-default" --snapshots 0,1,2 > /dev/null 2>&1; echo $? > "$root/plot.rc"
  "$bin" run $E/bad/scenario.toml --out "$root/bad" > "$root/bad.stdout" 2> "$root/bad.stderr"; echo $? > "$root/bad.rc"
  "$bin" run $E/homework-b/scenario.toml --out "$root/a-default" > "$root/guard.stdout" 2> "$root/guard.stderr"; echo $? > "$root/guard.rc"
}

mask() { # FILE ROOT: wall-clock values and the output root masked
  awk -F, -v OFS=, 'FILENAME ~ /compare.csv$/ && FNR > 1 {$5 = "W"} {print}' "$1" \
    | awk '/^(implicit-euler|newmark|verlet|symplectic-euler|forward-euler) +[0-9]/ {$5 = "W"} {print}' \
    | sed -E 's/"wall_seconds": [0-9.e+-]+/"wall_seconds": W/; s/[0-9]+\.[0-9]+ s\b/T s/g' \
    | sed "s#$2#ROOT#g"
}

cases "$base_bin" "$work/base"
cases "$new_bin" "$work/new"
same=0; masked=0; different=0
while IFS= read -r f; do
  rel=${f#"$work/base/"}
  if [ ! -e "$work/new/$rel" ]; then echo "missing: $rel"; different=$((different + 1)); continue; fi
  if cmp -s "$f" "$work/new/$rel"; then same=$((same + 1)); continue; fi
  case "$rel" in
    *summary.json|*compare.json|*compare.csv|*.stdout|*.stderr)
      if diff <(mask "$f" "$work/base") <(mask "$work/new/$rel" "$work/new") > /dev/null; then
        masked=$((masked + 1)); continue
      fi;;
  esac
  echo "different: $rel"; different=$((different + 1))
done < <(find "$work/base" -type f | sort)
extra=$(comm -13 <(cd "$work/base" && find . -type f | sort) <(cd "$work/new" && find . -type f | sort) | wc -l)
echo "$(find "$work/base" -type f | wc -l) files: $same identical (cmp), $masked identical once wall-clock values and the folder path are masked, $different different, $extra only in the new run"
[ "$different" -eq 0 ] && [ "$extra" -eq 0 ]
