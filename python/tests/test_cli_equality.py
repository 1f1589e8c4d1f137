"""Network (b) from Python equals the CLI's trajectory.csv bit for bit (np.array_equal)."""

import numpy as np
import pytest

import springnet as sn

from conftest import EXAMPLES


def read(folder, stem):
    table = np.loadtxt(folder / f"{stem}.csv", delimiter=",", skiprows=1)
    return table[:, 0], table[:, 1:]


def network_b():
    b = EXAMPLES / "homework-b"
    return sn.Network.from_files(b / "nodes.txt", b / "springs.txt", fixed=[0, 2], mass=1.0)


@pytest.mark.parametrize("method", ["implicit-euler", "newmark"])
def test_network_b_trajectory_equals_the_cli(cli, method):
    out = cli(EXAMPLES / "homework-b" / "scenario.toml", "--method", method)
    t_cli, x_cli = read(out, "trajectory")
    _, v_cli = read(out, "velocity")

    sim = sn.Simulation(network_b(), method=method, dt=0.1, tolerance=1e-6, max_iterations=50)
    res = sim.run(t_end=100.0)
    assert res.x.shape == (1001, 4, 2)
    assert np.array_equal(res.t, t_cli)
    assert np.array_equal(res.x.reshape(len(res.t), -1), x_cli)
    assert np.array_equal(res.v.reshape(len(res.t), -1), v_cli)

    # The energy columns and the summary's figures are the CLI's too.
    header = (out / "energy.csv").read_text().split("\n", 1)[0].split(",")[1:]
    energy = np.loadtxt(out / "energy.csv", delimiter=",", skiprows=1)
    assert list(res.energy) == header
    for k, name in enumerate(header):
        assert np.array_equal(res.energy[name], energy[:, k + 1]), name
    import json

    summary = json.loads((out / "summary.json").read_text())
    for key in ["steps", "frames", "newton_iterations", "energy_lost_fraction", "energy_drift", "final"]:
        assert res.summary[key] == summary[key], key


@pytest.mark.parametrize("method", ["implicit-euler", "newmark"])
def test_stepping_one_step_at_a_time_equals_the_cli(cli, method):
    out = cli(EXAMPLES / "homework-b" / "scenario.toml", "--method", method)
    _, x_cli = read(out, "trajectory")
    sim = sn.Simulation(network_b(), method=method, dt=0.1)
    rows = [sim.x.reshape(-1)]
    for _ in range(1000):
        sim.step()
        rows.append(sim.x.reshape(-1))
    assert sim.t == 100.0
    assert np.array_equal(np.array(rows), x_cli)


def test_run_scenario_in_memory_and_into_a_folder_equal_the_cli(cli, tmp_path):
    scenario = EXAMPLES / "homework-b" / "scenario.toml"
    _, x_cli = read(cli(scenario), "trajectory")
    in_memory = sn.run_scenario(scenario)
    assert np.array_equal(in_memory.x.reshape(len(in_memory.t), -1), x_cli)
    written = sn.run_scenario(scenario, out=tmp_path / "out")
    assert (tmp_path / "out" / "summary.json").is_file()
    assert np.array_equal(written.x, in_memory.x)
    assert written.summary["status"] == "completed"
    assert written.summary["energy_lost_fraction"] == in_memory.summary["energy_lost_fraction"]


def test_a_network_from_arrays_runs_as_the_same_network_from_files():
    b = EXAMPLES / "homework-b"
    from_arrays = sn.Network(
        positions=np.loadtxt(b / "nodes.txt", delimiter=","), springs=np.loadtxt(b / "springs.txt", delimiter=","), fixed=[0, 2], mass=1.0
    )
    assert np.array_equal(from_arrays.positions, network_b().positions)
    a = sn.run(network=from_arrays, dt=0.1, t_end=10.0, method="newmark")
    b_ = sn.run(nodes=b / "nodes.txt", springs=b / "springs.txt", fixed=[0, 2], dt=0.1, t_end=10.0, method="newmark")
    assert np.array_equal(a.x, b_.x)


def test_a_scenario_key_reaches_the_core_unchanged(cli):
    """Keywords are scenario keys handed to serde: `damping` ([integrator]), `every`
    ([output]), and a table given whole, as the CLI reads them from TOML."""
    out = cli(EXAMPLES / "homework-b" / "scenario.toml", "--damping", "0.5", "--every", "10", "--beta", "0.3",
              "--method", "newmark")
    t_cli, x_cli = read(out, "trajectory")
    res = sn.Simulation(network_b(), method="newmark", dt=0.1, damping=0.5, every=10,
                        integrator={"beta": 0.3}).run(100.0)
    assert np.array_equal(res.t, t_cli)
    assert np.array_equal(res.x.reshape(len(res.t), -1), x_cli)
    assert "dissipated" in res.energy and res.energy["dissipated"][-1] > 0
    with pytest.raises(sn.InputError, match="unknown field `tolerence`"):
        sn.Simulation(network_b(), dt=0.1, tolerence=1e-6)


def test_a_key_added_to_the_scenario_since_is_a_keyword_with_no_python_change(cli):
    """`velocity` (initial velocities, added by the loads work after this package was
    written) reaches the core as a top-level key, and the run equals the CLI's."""
    out = cli(EXAMPLES / "homework-b" / "scenario.toml", "--velocity", "0.5,-0.25", "--method", "newmark")
    t_cli, x_cli = read(out, "trajectory")
    _, v_cli = read(out, "velocity")
    res = sn.Simulation(network_b(), method="newmark", dt=0.1, velocity=[0.5, -0.25]).run(100.0)
    assert np.array_equal(res.x.reshape(len(res.t), -1), x_cli)
    assert np.array_equal(res.v.reshape(len(res.t), -1), v_cli)
    assert res.v[0, 1].tolist() == [0.5, -0.25] and res.v[0, 0].tolist() == [0.0, 0.0]  # node 0 is fixed
