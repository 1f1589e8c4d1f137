"""The CLI's warnings (`warning: …` on stderr, `warnings` in summary.json) are Python
warnings of the category sn.SpringnetWarning, raised when a run or a solve is set up,
and kept in the result's summary."""

import json
import warnings

import numpy as np
import pytest

import springnet as sn

from conftest import EXAMPLES


# A pendulum (node 0 fixed, node 1 on a spring) and `lonely` nodes that no spring touches.
def with_lonely_nodes(lonely):
    positions = [[0.0, 0.0], [0.0, -1.0]] + [[float(k), 1.0] for k in range(1, lonely + 1)]
    return np.array(positions), np.array([[0, 1, 100.0]])


def test_a_node_with_no_spring_warns_as_the_cli_does(cli, tmp_path):
    positions, springs = with_lonely_nodes(1)
    np.savetxt(tmp_path / "nodes.txt", positions)
    np.savetxt(tmp_path / "springs.txt", springs, fmt="%d %d %.17g")
    out = cli("--nodes", tmp_path / "nodes.txt", "--springs", tmp_path / "springs.txt", "--fixed", "0",
              "--dt", "0.01", "--t-end", "0.1")
    expected = json.loads((out / "summary.json").read_text())["warnings"]
    assert any("1 node(s) have no spring: 2 (line 3); they fall freely" in w for w in expected), expected

    net = sn.Network.from_files(tmp_path / "nodes.txt", tmp_path / "springs.txt", fixed=[0])
    assert net.warnings == expected
    with pytest.warns(sn.SpringnetWarning) as caught:
        sim = sn.Simulation(net, dt=0.01)
    assert [str(w.message) for w in caught] == expected
    assert all(w.category is sn.SpringnetWarning and issubclass(w.category, UserWarning) for w in caught)
    assert caught[0].filename == __file__  # located at the caller's line
    res = sim.run(0.1)
    assert res.summary["warnings"] == expected
    # The same network from arrays names the array, not a temporary file.
    from_arrays = sn.Network(positions=positions, springs=springs, fixed=[0])
    with pytest.warns(sn.SpringnetWarning, match=r"^positions array:3: 1 node\(s\) have no spring: 2 \(line 3\)"):
        res = sn.Simulation(from_arrays, dt=0.01).run(0.1)
    assert res.summary["warnings"][0].startswith("positions array:3:")


def test_many_such_nodes_are_one_warning_with_a_count():
    """The core groups them as the CLI prints them: the first few nodes, then a count."""
    net = sn.Network(*with_lonely_nodes(12), fixed=[0])
    with pytest.warns(sn.SpringnetWarning, match=r"12 node\(s\) have no spring: 2 \(line 3\), .*, 11 \(line 12\), and 2 more; they fall freely") as caught:
        sn.Simulation(net, dt=0.01)
    lonely = [w for w in caught if "have no spring" in str(w.message)]
    assert len(lonely) == 1


def test_warnings_are_about_the_scenario_run_with_all_its_settings():
    """The tensile lattice alone has no fixed node (a part falls freely); its [[motion]]
    clamps it, so a simulation with the motions warns of nothing, as the CLI's run of
    examples/tensile-lattice."""
    folder = EXAMPLES / "tensile-lattice"
    net = sn.Network.from_files(folder / "nodes.txt", folder / "springs.txt", mass=0.001, gravity=[0.0, 0.0])
    assert any("tied to no fixed node" in w for w in net.warnings)
    with pytest.warns(sn.SpringnetWarning, match="tied to no fixed node"):
        sn.Simulation(net, dt=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim = sn.Simulation(net, dt=0.01, motion=[{"nodes": [0, 21, 42, 63, 84, 105]}])
        assert sim.warnings == []
        assert sn.run_scenario(folder / "scenario.toml").summary["warnings"] == []


def test_run_scenario_and_equilibrium_warn(tmp_path):
    # Two springs, one of them tied to the fixed node 0: the other part falls freely. (The
    # drop example's sheet rests on the ground, which holds it: no such warning there.)
    (tmp_path / "nodes.txt").write_text("0 0\n1 0\n3 0\n4 0\n")
    (tmp_path / "springs.txt").write_text("0 1 10\n2 3 10\n")
    (tmp_path / "s.toml").write_text(
        'nodes = "nodes.txt"\nsprings = "springs.txt"\nfixed = [0]\nmass = 1.0\n'
        "[time]\ndt = 0.1\nend = 0.2\n[output]\nplots = false\n"
    )
    with pytest.warns(sn.SpringnetWarning, match="tied to no fixed node"):
        res = sn.run_scenario(tmp_path / "s.toml", out=tmp_path / "two-parts")
    assert any("tied to no fixed node" in w for w in res.summary["warnings"])
    with warnings.catch_warnings():
        warnings.simplefilter("error", sn.SpringnetWarning)
        res = sn.run_scenario(EXAMPLES / "drop" / "scenario.toml", out=tmp_path / "drop")
    assert not any("tied to no fixed node" in w for w in res.summary["warnings"])
    with pytest.warns(sn.SpringnetWarning, match="have no spring"):
        sn.equilibrium(sn.Network(*with_lonely_nodes(1), fixed=[0, 2]))
