"""Driver of bench/compare.sh: see there."""
import json
import math
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

STEPS = 3  # implicit steps timed per run (Δt = 0.01 s from rest)
RUNS = 3  # springnet runs per size; the median is reported
LIMIT = 60.0  # s per step: a peer predicted slower is skipped
AGREE = 1e-8  # m


def springnet_run(binary, scenario, out):
    """Time per step (s), Newton iterations per step, peak memory (KiB), positions."""
    timing = out.with_suffix(".time")
    subprocess.run(
        ["/usr/bin/time", "-f", "%M", "-o", str(timing), str(binary), "run", str(scenario),
         "--t-end", str(STEPS * 0.01), "--every", str(STEPS), "--no-energy", "--force",
         "--out", str(out)],
        check=True, stdout=subprocess.DEVNULL)
    summary = json.loads((out / "summary.json").read_text())
    positions = [c for node in summary["final"]["positions"] for c in node]
    return (summary["wall_seconds"] / STEPS, summary["newton_iterations"]["total"] / STEPS,
            int(timing.read_text().split()[-1]), positions)


def peer_run(python, peer, scenario, out):
    """Median time per step (s) and final positions of a peer."""
    subprocess.run([python, str(peer), str(scenario), str(STEPS), str(out)], check=True)
    result = json.loads(Path(out).read_text())
    return statistics.median(result["seconds_per_step"]), result["positions"]


def main():
    root = Path(sys.argv[1])
    sizes = [int(s) for s in sys.argv[2:]] or [100, 400, 1600, 6400, 25600, 100000, 500000]
    binary = root / "target/release/springnet"
    python = sys.executable
    peers = {"seed (dense NumPy)": (root / "bench/peers/seed_dense.py", 3.0),
             "SciPy sparse": (root / "bench/peers/scipy_sparse.py", 1.5)}
    last = {name: None for name in peers}  # (dofs, seconds) of the last measured size
    work = Path(tempfile.mkdtemp(prefix="springnet-compare-"))
    rows = []
    for nodes in sizes:
        side = round(math.sqrt(nodes))
        case = work / f"sheet-{side}"
        subprocess.run([str(binary), "generate", "sheet", "--nx", str(side), "--ny", str(side),
                        "--shear", "--out", str(case)], check=True, stdout=subprocess.DEVNULL)
        scenario = case / "scenario.toml"
        runs = [springnet_run(binary, scenario, case / f"out-{r}") for r in range(RUNS)]
        seconds = statistics.median(r[0] for r in runs)
        iterations, memory, positions = runs[0][1], max(r[2] for r in runs), runs[0][3]
        dofs = 2 * side * (side - 1)
        row = {"nodes": side * side, "dofs": dofs, "springnet": seconds,
               "iterations": iterations, "memory": memory}
        for name, (script, exponent) in peers.items():
            previous = last[name]
            if previous and previous[1] * (dofs / previous[0]) ** exponent > LIMIT:
                row[name] = None  # skipped
                continue
            peer_seconds, peer_positions = peer_run(python, script, scenario, case / f"{script.stem}.json")
            difference = max(abs(a - b) for a, b in zip(positions, peer_positions))
            if difference >= AGREE:
                sys.exit(f"{name} ends {difference:.3e} m from springnet at {nodes} nodes: not comparable")
            row[name] = peer_seconds
            row[name + " Δx"] = difference
            last[name] = (dofs, peer_seconds)
        rows.append(row)
        print(f"measured {side * side} nodes", file=sys.stderr)
    print("| nodes | free DOFs | springnet ms/step | Newton its/step | springnet peak MiB "
          "| seed dense NumPy ms/step | ratio | SciPy sparse ms/step | ratio | max Δx vs peers (m) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        cells = [f"{r['nodes']:,}", f"{r['dofs']:,}", f"{1e3 * r['springnet']:.3g}",
                 f"{r['iterations']:.3g}", f"{r['memory'] / 1024:.0f}"]
        differences = []
        for name in peers:
            if r[name] is None:
                cells += ["skipped (> 60 s)", "–"]
            else:
                cells += [f"{1e3 * r[name]:.4g}", f"{r[name] / r['springnet']:.0f}×"]
                differences.append(r[name + " Δx"])
        cells.append(f"{max(differences):.1e}" if differences else "–")
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
