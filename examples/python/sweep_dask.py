"""A methods × Δt sweep of homework network (b) on Dask: the share of the available
energy each run loses (`energy_lost_fraction` of its summary), plotted with matplotlib.

    python examples/python/sweep_dask.py                      # a LocalCluster on this machine
    python examples/python/sweep_dask.py --scheduler tcp://host:8786   # a real cluster

The only change for a real cluster is the one line that makes the client:
`Client(LocalCluster(...))` becomes `Client("tcp://host:8786")` (`--scheduler` does it);
every worker needs `pip install ./python` and the example's files at the same path
(or a shared file system). Each task is one `sn.run`, which releases the GIL, so the
threads of a worker run in parallel. springnet brings no scheduler of its own.
"""

import argparse
import itertools
import pathlib

import numpy as np

import springnet as sn

HERE = pathlib.Path(__file__).resolve().parent
NETWORK_B = HERE.parent / "homework-b"

METHODS = ["implicit-euler", "newmark", "symplectic-euler", "verlet"]
DTS = [0.01, 0.02, 0.05, 0.1, 0.2]


def lost_fraction(method: str, dt: float, t_end: float) -> dict:
    """One run of network (b): the share of the energy available above the static
    equilibrium that it lost by `t_end` (NaN when it diverged)."""
    try:
        res = sn.run(
            nodes=NETWORK_B / "nodes.txt",
            springs=NETWORK_B / "springs.txt",
            fixed=[0, 2],
            mass=1.0,
            dt=dt,
            t_end=t_end,
            method=method,
            every=max(1, round(t_end / dt)),
        )
        lost = res.summary["energy_lost_fraction"]
    except sn.SolverError:
        lost = float("nan")
    return {"method": method, "dt": dt, "lost": lost}


def main() -> None:
    from dask.distributed import Client, LocalCluster

    parser = argparse.ArgumentParser()
    parser.add_argument("--scheduler", help="address of a running scheduler, e.g. tcp://host:8786")
    parser.add_argument("--t-end", type=float, default=100.0)
    parser.add_argument("--dts", type=float, nargs="*", default=DTS)
    parser.add_argument("--methods", nargs="*", default=METHODS)
    parser.add_argument("--plot", default="sweep.png")
    args = parser.parse_args()

    # The one line that changes for a real cluster:
    client = Client(args.scheduler) if args.scheduler else Client(LocalCluster(n_workers=2, threads_per_worker=1))
    with client:
        grid = list(itertools.product(args.methods, args.dts))
        futures = client.map(lost_fraction, [m for m, _ in grid], [dt for _, dt in grid], t_end=args.t_end, pure=False)
        rows = client.gather(futures)

    print(f"{'method':>18} " + " ".join(f"{dt:>9g}" for dt in args.dts))
    for method in args.methods:
        cells = [r["lost"] for r in rows if r["method"] == method]
        print(f"{method:>18} " + " ".join("diverged " if np.isnan(c) else f"{c:9.2%}" for c in cells))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for method in args.methods:
        cells = [(r["dt"], r["lost"]) for r in rows if r["method"] == method]
        ax.plot([c[0] for c in cells], [100 * c[1] for c in cells], "o-", label=method)
    ax.set_xscale("log")
    ax.set_xlabel("Δt (s)")
    ax.set_ylabel(f"energy lost by t = {args.t_end:g} s (% of available)")
    ax.set_title("network (b): numerical damping by method")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.plot, dpi=120)
    print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
