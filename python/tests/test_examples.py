"""The examples under examples/python run top to bottom: the notebook through nbclient,
the Dask sweep on a LocalCluster with a small grid."""

import subprocess
import sys

import pytest

from conftest import ROOT

PYTHON_EXAMPLES = ROOT / "examples" / "python"


def test_the_homework_notebook_runs_top_to_bottom():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    notebook = nbformat.read(PYTHON_EXAMPLES / "homework.ipynb", as_version=4)
    client = nbclient.NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(PYTHON_EXAMPLES)}}
    )
    client.execute()
    printed = "".join(
        output.get("text", "")
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.outputs
        if output.get("name") == "stdout"
    )
    assert "Δt_crit = 0.3651 s" in printed
    assert "(b)   implicit-euler: 1001 frames, energy lost 100.00 %" in printed
    assert "implicit Euler ends at the equilibrium: True" in printed
    figures = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs if "image/png" in o.get("data", {})]
    assert len(figures) == 3


def test_the_dask_sweep_runs_on_a_local_cluster(tmp_path):
    pytest.importorskip("dask.distributed")
    plot = tmp_path / "sweep.png"
    done = subprocess.run(
        [sys.executable, str(PYTHON_EXAMPLES / "sweep_dask.py"), "--t-end", "20", "--dts", "0.05", "0.2",
         "--methods", "implicit-euler", "newmark", "--plot", str(plot)],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    rows = {line.split()[0]: line.split()[1:] for line in lines if line.strip().startswith(("implicit", "newmark"))}
    # Implicit Euler loses more of the energy than Newmark at each Δt.
    for a, b in zip(rows["implicit-euler"], rows["newmark"]):
        assert float(a.rstrip("%")) > float(b.rstrip("%"))
    assert plot.stat().st_size > 10_000
