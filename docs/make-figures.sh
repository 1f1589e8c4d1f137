#!/usr/bin/env bash
# Remakes the pictures of the README and docs/ with springnet itself: network (b)
# (shape, y(t), the compare overlay, the animation), the tensile lattice's
# force–displacement curve, the tensegrity prism, the notched sheet and the drop.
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
cp "$work/compare/plots/compare_y_node3_end.png" docs/homework-b-compare_y_node3_end.png
cp "$work/run/animation.gif" docs/homework-b-animation.gif
"$bin" run examples/tensile-lattice/scenario.toml --out "$work/lattice" --quiet >/dev/null
cp "$work/lattice/plots/force_displacement.png" docs/tensile-lattice-force_displacement.png
"$bin" run examples/tensegrity/scenario.toml --out "$work/tensegrity" --quiet >/dev/null
cp "$work/tensegrity/plots/shape_equilibrium.png" docs/tensegrity-equilibrium.png
cp "$work/tensegrity/plots/shape_t0.png" docs/tensegrity-t0.png
"$bin" run examples/notched-sheet/scenario.toml --out "$work/notched" --quiet >/dev/null
cp "$work/notched/plots/shape_t0.5.png" docs/notched-sheet-t0.5.png
cp "$work/notched/plots/force_displacement.png" docs/notched-sheet-force_displacement.png

# Contact (docs/contact.md): the drop, the drape and the walker with their animations,
# and the drop landing and at rest.
for example in drop drape walker; do
  "$bin" run "examples/$example/scenario.toml" --out "$work/$example" --quiet --animate >/dev/null
  cp "$work/$example/animation.gif" "docs/$example-animation.gif"
done
cp "$work/drop/plots/shape_t0.5.png" docs/drop-shape_t0.5.png
cp "$work/drop/plots/shape_t3.png" docs/drop-shape_t3.png
cp "$work/drape/plots/shape_t2.png" docs/drape-shape_t2.png
cp "$work/walker/plots/shape_t10.png" docs/walker-shape_t10.png
ls -la docs
