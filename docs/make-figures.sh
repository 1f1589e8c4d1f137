#!/usr/bin/env bash
# Remakes the README's pictures of network (b) with springnet itself.
#
#   bash docs/make-figures.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
cargo build --release --locked >/dev/null
bin=target/release/springnet
work=target/readme-figures
rm -rf "$work"
"$bin" run examples/homework-b/scenario.toml --out "$work/run" --animate >/dev/null
"$bin" compare examples/homework-b/scenario.toml \
  --methods implicit-euler,newmark,forward-euler,symplectic-euler,verlet,newmark \
  --dt 0.1,0.1,0.1,0.1,0.1,0.001 --out "$work/compare" | sed -n '/^method/,/reference)$/p'
cp "$work/run/plots/shape_t1.png" docs/homework-b-shape_t1.png
cp "$work/run/plots/y_free_nodes.png" docs/homework-b-y_free_nodes.png
cp "$work/compare/plots/compare_y_node3.png" docs/homework-b-compare_y_node3.png
cp "$work/run/animation.gif" docs/homework-b-animation.gif
ls -la docs

# Contact (docs/contact.md): the drop, the drape and the walker, each with its animation.
for example in drop drape walker; do
  "$bin" run "examples/$example/scenario.toml" --out "$work/$example" --animate >/dev/null
  cp "$work/$example/animation.gif" "docs/$example-animation.gif"
done
cp "$work/drop/plots/shape_t0.5.png" docs/drop-shape_t0.5.png
cp "$work/drop/plots/shape_t3.png" docs/drop-shape_t3.png
cp "$work/drape/plots/shape_t2.png" docs/drape-shape_t2.png
cp "$work/walker/plots/shape_t10.png" docs/walker-shape_t10.png
