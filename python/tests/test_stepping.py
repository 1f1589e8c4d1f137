"""The stepping API: state setters between steps (a controller), chunked stepping, and
the grid the times stay on."""

import numpy as np
import pytest

import springnet as sn

from conftest import EXAMPLES


def network_b():
    b = EXAMPLES / "homework-b"
    return sn.Network.from_files(b / "nodes.txt", b / "springs.txt", fixed=[0, 2], mass=1.0)


def test_a_controller_holding_a_node_by_setting_x_and_v():
    """Node 3 (the lowest) is held at its initial height by resetting its y and vy after
    every step: it stays there while the free run lets it fall. Node 1 shares no spring
    with node 3 (network (b): springs 0-1, 1-2, 0-3, 2-3), so it moves as in the free
    run, to Newton's tolerance: the stopping test is on the whole residual, node 3's
    too, so the two runs may take different numbers of iterations in a step (1.2e-9 m
    apart at worst over the 300 steps; they were equal to the bit by chance before the
    force took its one-division form)."""
    net = network_b()
    held = sn.Simulation(net, method="implicit-euler", dt=0.1)
    free = sn.Simulation(net, method="implicit-euler", dt=0.1)
    y0 = net.positions[3, 1]
    for _ in range(300):
        held.step()
        free.step()
        x, v = held.x, held.v
        x[3, 1], v[3, 1] = y0, 0.0
        held.x, held.v = x, v
        assert held.x[3, 1] == y0
        assert np.abs(held.x[1] - free.x[1]).max() < 1e-8
    assert free.x[3, 1] < y0 - 0.5
    assert abs(held.x[3, 1] - y0) == 0.0
    assert held.x[3, 0] == pytest.approx(1.0, abs=1e-12)  # symmetric between nodes 0 and 2
    # Setting the state copies it: the array given stays the caller's.
    x = held.x
    held.x = x
    x[0, 0] = 99.0
    assert held.x[0, 0] != 99.0


def test_steps_in_chunks_equal_one_run():
    net = network_b()
    whole = sn.Simulation(net, method="newmark", dt=0.1).run(t_end=30.0)
    sim = sn.Simulation(net, method="newmark", dt=0.1)
    sim.step(100)
    for _ in range(50):
        sim.step()
    rest = sim.run(t_end=30.0)
    assert rest.t[0] == sim.dt * 150 and rest.t[-1] == 30.0
    assert np.array_equal(rest.x, whole.x[150:])
    assert np.array_equal(sim.x, whole.x[-1])


def test_times_stay_on_the_grid():
    sim = sn.Simulation(network_b(), dt=0.1)
    sim.step(3)
    assert sim.t == 3 * 0.1 and sim.steps == 3
    with pytest.raises(ValueError, match="not a step of dt"):
        sim.t = 0.25
    sim.t = 10 * 0.1
    assert sim.steps == 10
    with pytest.raises(ValueError, match="6 values given for 8 DOFs"):
        sim.x = np.zeros((3, 2))
    with pytest.raises(ValueError, match="t_end"):
        sim.run(t_end=0.5)


def test_every_keeps_the_grid_steps_counted_from_zero():
    sim = sn.Simulation(network_b(), dt=0.1)
    sim.step(3)
    res = sim.run(t_end=2.0, every=5)
    # The state it started from, then steps 5, 10, 15, 20.
    assert np.allclose(res.t, [0.3, 0.5, 1.0, 1.5, 2.0])
    assert res.x.shape == (5, 4, 2) and res.energy["total"].shape == (5,)
    assert res.summary["status"] == "completed"


def test_springs_with_a_rest_length_column():
    """An (m, 4) springs array gives each spring its rest length: here 2 m for nodes 1 m
    apart, so ε = −½ and E = ½ k l ε² = ½ · 100 · 2 · ¼ = 25 J at t = 0."""
    net = sn.Network(positions=[[0.0, 0.0], [1.0, 0.0]], springs=[[0, 1, 100.0, 2.0]], fixed=[0], gravity=[0.0, 0.0])
    res = sn.Simulation(net, dt=0.01).run(t_end=0.1)
    assert res.energy["elastic"][0] == pytest.approx(25.0, rel=1e-12)
    assert res.x[-1, 1, 0] > 1.0  # the compressed spring pushes node 1 away
