"""Errors are Python exceptions: InputError (a ValueError) with the CLI's file:line,
SolverError (a RuntimeError) with the step, time and residual history, and Ctrl-C as
KeyboardInterrupt with the simulation left usable."""

import json
import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import springnet as sn

from conftest import EXAMPLES


def test_a_bad_nodes_file_is_an_input_error_with_file_and_line(homework):
    folder = homework("b")
    lines = (folder / "nodes.txt").read_text().splitlines()
    lines[2] = "1.0 abc"
    (folder / "nodes.txt").write_text("\n".join(lines) + "\n")
    with pytest.raises(sn.InputError) as caught:
        sn.Network.from_files(folder / "nodes.txt", folder / "springs.txt", fixed=[0, 2])
    assert isinstance(caught.value, ValueError)
    assert f"{folder / 'nodes.txt'}:3" in str(caught.value)
    with pytest.raises(sn.InputError, match=r"scenario.toml"):
        (folder / "scenario.toml").write_text((folder / "scenario.toml").read_text() + "\nbogus = 1\n")
        sn.run_scenario(folder / "scenario.toml")


def test_bad_arrays_name_the_row():
    with pytest.raises(sn.InputError, match=r"springs array:2: spring 1 joins node 1 to itself"):
        sn.Network(positions=[[0.0, 0.0], [1.0, 0.0]], springs=[[0, 1, 1.0], [1, 1, 1.0]])
    with pytest.raises(sn.InputError, match="fixed node 5 does not exist"):
        sn.Network(positions=[[0.0, 0.0], [1.0, 0.0]], springs=[[0, 1, 1.0]], fixed=[5])
    with pytest.raises(sn.InputError, match="shape"):
        sn.Network(positions=np.zeros((3, 4)), springs=[[0, 1, 1.0]])


def test_a_failing_newton_solve_is_a_solver_error_with_its_history():
    b = EXAMPLES / "homework-b"
    net = sn.Network.from_files(b / "nodes.txt", b / "springs.txt", fixed=[0, 2])
    sim = sn.Simulation(net, dt=0.1, max_iterations=1, max_halvings=0, tolerance=1e-12)
    with pytest.raises(sn.SolverError) as caught:
        sim.run(t_end=1.0)
    error = caught.value
    assert isinstance(error, RuntimeError)
    assert error.step == 1 and error.time == 0.0 and error.kind == "step"
    assert len(error.residual_history) >= 1 and error.residual_history[0] > 0
    assert error.likely_cause
    assert "step 1 (t = 0 s → 0.1 s) failed" in str(error)
    # The frames before the failure are kept, and the simulation is where it stopped.
    assert len(error.result.t) == 1 and sim.t == 0.0
    with pytest.raises(sn.SolverError):
        sim.step()


CHILD = textwrap.dedent(
    """
    import json, sys
    import numpy as np, springnet as sn
    n = 40
    xs, ys = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float))
    positions = np.column_stack([xs.ravel(), ys.ravel()])
    springs = [[i * n + j, i * n + j + 1, 1e3] for i in range(n) for j in range(n - 1)]
    springs += [[i * n + j, (i + 1) * n + j, 1e3] for i in range(n - 1) for j in range(n)]
    springs += [[i * n + j, (i + 1) * n + j + 1, 1e3] for i in range(n - 1) for j in range(n - 1)]
    net = sn.Network(positions=positions, springs=np.array(springs), fixed=list(range(n)))
    sim = sn.Simulation(net, dt=1e-3)
    print("ready", flush=True)
    try:
        sim.run(t_end=1e4, every=50)  # 10^7 steps: only Ctrl-C ends it
        print(json.dumps({"interrupted": False}))
    except KeyboardInterrupt as e:
        t_stop, kept = sim.t, len(e.result.t)
        # Frames are kept every 50 steps, as the CLI keeps them; the state is the last step.
        last_equal = bool(e.result.t[-1] <= t_stop < e.result.t[-1] + 50 * sim.dt)
        sim.step()
        print(json.dumps({"interrupted": True, "t": t_stop, "kept": kept, "last_equal": last_equal,
                          "after": sim.t, "dt": sim.dt, "status": e.result.summary["status"]}))
    """
)


def test_sigint_to_a_child_raises_keyboard_interrupt_and_the_state_stays_usable():
    child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready"
        import time

        time.sleep(1.0)
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    report = json.loads(out.strip().splitlines()[-1])
    assert report["interrupted"], report
    assert report["t"] > 0 and report["kept"] >= 2 and report["last_equal"]
    assert report["status"] == "interrupted"
    assert report["after"] == pytest.approx(report["t"] + report["dt"], abs=1e-12)
