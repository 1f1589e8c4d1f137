"""What loads (issue 14) and contact (issue 15) add to a run is reachable from Python and
equals the CLI's files bit for bit: the obstacles and [contact] as keywords, the contact
forces per kept frame (contacts.csv), the reactions (reactions.csv), the broken springs
(broken.csv, summary `broken`), every energy.csv column by name, and a static solve with
break_strain, loads, motions and obstacles (`--method static`)."""

import json
import shutil
import subprocess
import warnings

import numpy as np
import pytest

import springnet as sn

from conftest import EXAMPLES, cli_binary


def table(folder, stem):
    """A CSV file the CLI wrote: its column names and its rows."""
    path = folder / f"{stem}.csv"
    header = path.read_text().split("\n", 1)[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def assert_table_equals(columns, folder, stem):
    """`columns` (a Result's dict) holds exactly the columns of `folder/stem.csv` after
    `t`, in its order and bit for bit."""
    header, rows = table(folder, stem)
    assert list(columns) == header[1:], stem
    for k, name in enumerate(header[1:]):
        assert np.array_equal(columns[name], rows[:, k + 1]), f"{stem}.csv column {name}"


def assert_frames_equal(res, folder):
    _, x = table(folder, "trajectory")
    _, v = table(folder, "velocity")
    assert np.array_equal(res.t, x[:, 0])
    assert np.array_equal(res.x.reshape(len(res.t), -1), x[:, 1:])
    assert np.array_equal(res.v.reshape(len(res.t), -1), v[:, 1:])
    assert_table_equals(res.energy, folder, "energy")


# examples/drop/scenario.toml as keywords: the ground y ≥ 0 with Coulomb friction 0.3.
FLOOR = [{"kind": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0], "friction": 0.3}]
DROP = dict(method="implicit-euler", dt=0.005, tolerance=1e-6, every=2, velocity=[1.0, 0.0],
            obstacle=FLOOR, contact={"friction_velocity": 1e-3})


def drop_network():
    folder = EXAMPLES / "drop"
    return sn.Network.from_files(folder / "nodes.txt", folder / "springs.txt", mass=0.01)


def drop(net, **settings):
    """A simulation of the drop; the sheet is held by nothing but the floor, which a time
    method's friction makes a support: no "tied to no fixed node" warning (the CLI's
    warnings reach Python as warnings)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sim = sn.Simulation(net, **settings)
    assert not [w for w in caught if "tied to no fixed node" in str(w.message)]
    return sim


def test_a_drop_on_a_floor_with_friction_from_keywords_equals_the_cli(cli):
    out = cli(EXAMPLES / "drop" / "scenario.toml")
    res = drop(drop_network(), **DROP).run(t_end=3.0)
    assert_frames_equal(res, out)
    assert_table_equals(res.contacts, out, "contacts")
    # The automatic κ adapts, so contacts.csv ends with its `kappa` column.
    assert list(res.contacts) == ["active0", "normal0", "friction0", "kappa"]
    # It lands and slides: nodes in contact, a normal force near the sheet's weight
    # (105 nodes × 10 g × 9.81 m/s² = 10.3 N) at the end, friction while it slides.
    assert res.contacts["active0"][-1] > 0
    assert res.contacts["normal0"][-1] == pytest.approx(105 * 0.01 * 9.81, rel=1e-3)
    assert res.contacts["friction0"].max() > 0
    # energy.csv's `contact` (barrier energy), `friction` (work friction took out so
    # far) and `stiffening` (what raising the adaptive κ put in) columns, which the CLI
    # writes with obstacles, reach Python by name.
    assert list(res.energy)[-3:] == ["contact", "friction", "stiffening"]
    assert res.energy["friction"][-1] > 0 and np.all(np.diff(res.energy["friction"]) >= 0)
    assert np.all(np.diff(res.contacts["kappa"]) >= 0)
    summary = json.loads((out / "summary.json").read_text())
    for key in ["steps", "frames", "newton_iterations", "final", "warnings", "contact"]:
        assert res.summary[key] == summary[key], key
    assert res.summary["contact"]["adaptive"] is True
    assert res.summary["contact"]["final_stiffness"] == res.contacts["kappa"][-1]
    assert res.reactions == {} and res.broken == {}


def test_a_given_contact_stiffness_is_fixed_and_adds_no_columns():
    # `contact = {"stiffness": κ}` reaches the scenario's [contact] stiffness: κ stays,
    # and the files have the columns of a fixed κ.
    settings = dict(DROP, contact={"friction_velocity": 1e-3, "stiffness": 80.0})
    res = drop(drop_network(), **settings).run(t_end=0.5)
    assert list(res.contacts) == ["active0", "normal0", "friction0"]
    assert list(res.energy)[-2:] == ["contact", "friction"]
    assert res.summary["contact"] == {"distance": pytest.approx(1.0198e-3, rel=1e-4),
                                      "stiffness": 80.0, "adaptive": False,
                                      "final_stiffness": 80.0}


def test_a_drop_stepped_one_step_at_a_time_equals_one_run():
    """Stepping with contact and lagged friction: the steps of `sim.step()` equal the
    frames of one `sim.run` with every = 1 (kept frames are where both refactorise)."""
    settings = dict(DROP, every=1)
    net = drop_network()
    whole = drop(net, **settings).run(t_end=0.5)
    sim = drop(net, **settings)
    rows = [sim.x]
    for _ in range(100):
        sim.step()
        rows.append(sim.x)
    assert np.array_equal(np.array(rows), whole.x)


def test_obstacle_and_contact_keys_are_checked_as_in_a_scenario_file():
    net = drop_network()
    with pytest.raises(sn.InputError, match="unknown field `frction`"):
        sn.Simulation(net, dt=0.005, obstacle=[{"kind": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0], "frction": 0.3}])
    # The core's check, located at the keyword (a scenario file's message names the file).
    with pytest.raises(sn.InputError, match=r"^keyword `obstacle\[0\]\.point`: obstacle 0 has 3 coordinates but the network is 2D"):
        sn.Simulation(net, dt=0.005, obstacle=[dict(FLOOR[0], point=[0.0, 0.0, 0.0], normal=[0.0, 1.0, 0.0])])
    with pytest.raises(sn.InputError, match="unknown field `distanse`"):
        sn.Simulation(net, dt=0.005, obstacle=FLOOR, contact={"distanse": 1e-3})
    with pytest.raises(sn.InputError, match=r'"forward-euler" cannot take obstacles'):
        sn.Simulation(net, method="forward-euler", dt=0.005, obstacle=FLOOR)
    with pytest.raises(sn.InputError, match=r"not a time integrator: sn\.equilibrium"):
        sn.Simulation(net, method="static", dt=0.005, obstacle=FLOOR)


def test_the_tensile_lattice_reactions_and_work_from_keywords_equal_the_cli(cli, tmp_path):
    """examples/tensile-lattice: the left edge clamped, the right edge pulled at 1 cm/s
    ([[motion]] as keywords): reactions.csv's columns by name, energy.csv's `external`
    and `supports`, summary `reactions`."""
    folder = EXAMPLES / "tensile-lattice"
    out = cli(folder / "scenario.toml")
    net = sn.Network.from_files(folder / "nodes.txt", folder / "springs.txt", mass=0.001, gravity=[0.0, 0.0])
    motion = [{"nodes": [0, 21, 42, 63, 84, 105]},
              {"nodes": [20, 41, 62, 83, 104, 125], "dofs": "x", "velocity": [0.01, 0.0]}]
    res = sn.Simulation(net, dt=0.01, every=10, motion=motion).run(t_end=10.0)
    assert_frames_equal(res, out)
    assert_table_equals(res.reactions, out, "reactions")
    assert {"external", "supports"} <= set(res.energy)
    summary = json.loads((out / "summary.json").read_text())
    assert res.summary["reactions"] == summary["reactions"]
    # The pulled edge's reactions balance the clamped edge's (quasi-static, no gravity):
    # Σ rx = 0 to the inertia of 1 g nodes, against a pull of ≈ 2 N.
    pulled = sum(res.reactions[f"rx{n}"][-1] for n in [20, 41, 62, 83, 104, 125])
    assert pulled > 1.0
    assert summary["reactions"]["sum"][0] == pytest.approx(0.0, abs=1e-3 * pulled)
    # run_scenario reads the same tables back from the files it writes.
    written = sn.run_scenario(folder / "scenario.toml", out=tmp_path / "lattice")
    assert_table_equals(written.reactions, out, "reactions")
    in_memory = sn.run_scenario(folder / "scenario.toml")
    assert_table_equals(in_memory.reactions, out, "reactions")


def test_the_notched_sheet_tears_as_in_the_cli(cli, tmp_path):
    """examples/notched-sheet: a grip pulled by a [[motion]], break_strain 3 %: broken.csv
    (and summary `broken`), energy.csv's `supports` and `fracture`, reactions.csv, the
    trajectory. To t = 0.35 s (the example runs to 0.8 s), by which the crack has started
    at the notch."""
    folder = tmp_path / "notched-sheet"
    shutil.copytree(EXAMPLES / "notched-sheet", folder)
    scenario = folder / "scenario.toml"
    text = scenario.read_text()
    assert "end = 0.8\n" in text
    scenario.write_text(text.replace("end = 0.8\n", "end = 0.35\n"))
    out = cli(scenario)
    res = sn.run_scenario(scenario)
    assert_frames_equal(res, out)
    assert {"supports", "fracture"} <= set(res.energy)
    header, breaks = table(out, "broken")
    assert header == ["spring", "t", "strain"] == list(res.broken)
    assert len(breaks) > 10
    assert np.array_equal(res.broken["spring"], breaks[:, 0].astype(np.int64))
    assert np.array_equal(res.broken["t"], breaks[:, 1])
    assert np.array_equal(res.broken["strain"], breaks[:, 2])
    assert np.all(np.abs(res.broken["strain"]) > 0.03)
    summary = json.loads((out / "summary.json").read_text())
    assert res.summary["broken"] == summary["broken"]
    assert_table_equals(res.reactions, out, "reactions")
    assert res.contacts == {}
    written = sn.run_scenario(scenario, out=tmp_path / "sheet")
    assert all(np.array_equal(written.broken[k], res.broken[k]) for k in res.broken)


def test_equilibrium_with_break_strain_and_motions_equals_the_cli_static(cli, tmp_path):
    """`sn.equilibrium` is the CLI's static solve: the tensile lattice pulled by 10 cm (a
    motion table's last row) with break_strain 9 %: the springs strained past it break
    and the equilibrium is found again, as `springnet run --method static` does."""
    folder = tmp_path / "lattice"
    shutil.copytree(EXAMPLES / "tensile-lattice", folder)
    (folder / "pull.csv").write_text("t,dx,dy\n0,0,0\n1,0.1,0\n")
    text = (folder / "scenario.toml").read_text()
    text = text.replace("velocity = [0.01, 0.0]", 'table = "pull.csv"')
    text = text.replace("gravity = [0.0, 0.0]", "gravity = [0.0, 0.0]\nbreak_strain = 0.09")
    (folder / "scenario.toml").write_text(text)
    out = cli(folder / "scenario.toml", "--method", "static")
    summary = json.loads((out / "summary.json").read_text())
    assert len(summary["broken"]) > 10

    net = sn.Network.from_files(folder / "nodes.txt", folder / "springs.txt", mass=0.001, gravity=[0.0, 0.0])
    motion = [{"nodes": [0, 21, 42, 63, 84, 105]},
              {"nodes": [20, 41, 62, 83, 104, 125], "dofs": "x", "table": str(folder / "pull.csv")}]
    eq = sn.equilibrium(net, full=True, motion=motion, break_strain=0.09)
    assert np.array_equal(eq["positions"], np.array(summary["equilibrium"]["positions"]))
    for key in ["residual_norm", "iterations", "potential_energy"]:
        assert eq[key] == summary["equilibrium"][key], key
    assert eq["reactions"] == summary["reactions"]
    assert eq["broken"]["spring"].tolist() == [b["spring"] for b in summary["broken"]]
    assert np.array_equal(sn.equilibrium(net, motion=motion, break_strain=0.09), eq["positions"])
    # Without break_strain nothing breaks, and the answer differs.
    plain = sn.equilibrium(net, full=True, motion=motion)
    assert plain["broken"] == {} and not np.array_equal(plain["positions"], eq["positions"])


def test_equilibrium_on_a_floor_equals_the_cli_static(cli):
    """The drop's sheet at rest on the ground: the barrier holds it up (no friction in a
    static solve), as `--method static` finds it."""
    out = cli(EXAMPLES / "drop" / "scenario.toml", "--method", "static")
    summary = json.loads((out / "summary.json").read_text())
    with pytest.warns(sn.SpringnetWarning, match="tied to no fixed node"):
        x = sn.equilibrium(drop_network(), obstacle=FLOOR, contact={"friction_velocity": 1e-3}, tolerance=1e-6)
    assert np.array_equal(x, np.array(summary["equilibrium"]["positions"]))
    # Its bottom row above the floor, by less than d̂ (1e-3 of the 1 m × 0.2 m sheet's
    # diagonal), where the barrier acts.
    assert 0.0 < x[:, 1].min() < 1e-3 * np.hypot(1.0, 0.2)


def test_setting_x_onto_or_into_an_obstacle_is_refused_and_leaves_the_state():
    """The hostile trial's P2: `sim.x` put node 0 of a floor scenario inside the floor,
    and the next step failed with "a spring may have collapsed". Like the CLI's check of
    a starting node, the setter refuses a node on or inside an obstacle, naming both."""
    net = sn.Network([[0.0, 0.1], [1.0, 0.1]], [[0, 1, 100.0]], mass=0.1)
    sim = sn.Simulation(net, dt=0.01, obstacle=FLOOR)
    before = sim.x
    with pytest.raises(ValueError, match=r"node 0 would be inside obstacle 0 \(depth 5\.000e-1 m\)"):
        sim.x = [[0.0, -0.5], [1.0, 0.1]]
    with pytest.raises(ValueError, match=r"node 1 would be on obstacle 0"):
        sim.x = [[0.0, 0.1], [1.0, 0.0]]
    assert np.array_equal(sim.x, before)
    # Outside is taken, and the run goes on from there.
    sim.x = [[0.0, 0.2], [1.0, 0.2]]
    sim.step(5)
    assert sim.x[:, 1].min() > 0.0


def test_equilibrium_names_the_nodes_a_break_tore_off_as_the_cli_does(tmp_path):
    """1 kg on a spring (k = 100 N, l = 1 m) under gravity: at the equilibrium
    ε = m g / k = 0.0981 > break_strain = 0.05, so the spring breaks and node 1 hangs by
    nothing: there is no equilibrium. `sn.equilibrium` gives the cause
    `springnet run --method static` gives (one function, `runner::static_failure_cause`),
    not "raise max_iterations"."""
    net = sn.Network(positions=[[0.0, 0.0], [0.0, -1.0]], springs=[[0, 1, 100.0]], fixed=[0], mass=1.0)
    with pytest.raises(sn.SolverError) as caught:
        sn.equilibrium(net, break_strain=0.05)
    message = str(caught.value)
    assert "1 spring broke past break_strain = 0.05" in message, message
    assert "tore 1 node (1) off every support" in message, message
    assert "raise max_iterations" not in message, message

    folder = tmp_path / "torn"
    folder.mkdir()
    (folder / "nodes.txt").write_text("0 0\n0 -1\n")
    (folder / "springs.txt").write_text("0 1 100\n")
    (folder / "scenario.toml").write_text(
        'nodes = "nodes.txt"\nsprings = "springs.txt"\nfixed = [0]\nmass = 1.0\nbreak_strain = 0.05\n'
        '[time]\ndt = 0.1\nend = 1.0\n[integrator]\nmethod = "static"\n[output]\nplots = false\n'
    )
    out = tmp_path / "torn-out"
    run = subprocess.run([str(cli_binary()), "run", str(folder / "scenario.toml"), "--out", str(out)],
                         capture_output=True, text=True)
    assert run.returncode != 0
    cli_cause = json.loads((out / "summary.json").read_text())["error"].split("likely cause: ", 1)[1]
    assert cli_cause in message, (message, cli_cause)
