"""Bad keywords and arguments are InputErrors that name the keyword and say what would be
right (the hostile trial's P1 and P3): a wrong type or a NaN is located at its keyword,
as the scenario file's errors are at their key, and a step count or ``every`` that is
not a whole number ≥ 1 (≥ 0 for ``step``) is refused, never truncated or wrapped."""

import math

import numpy as np
import pytest

import springnet as sn

# The test network, one spring along x, warns that nothing resists motion along y: true,
# and not what these tests are about.
pytestmark = pytest.mark.filterwarnings("ignore::springnet.SpringnetWarning")


def pendulum(**settings):
    return sn.Network(positions=[[0.0, 0.0], [1.0, 0.0]], springs=[[0, 1, 100.0]], fixed=[0], **settings)


@pytest.mark.parametrize(
    "settings, keyword, expected",
    [
        ({"dt": "0.01"}, "dt", r'invalid type: string "0.01", expected f64'),
        ({"dt": 0.01, "tolerance": "tight"}, "tolerance", "expected f64"),
        ({"dt": 0.01, "every": 2, "energy": 3}, "energy", "invalid type: integer `3`"),
        ({"dt": 0.01, "obstacle": {"kind": "plane", "point": [0, -1], "normal": [0, 1]}}, "obstacle", "expected a sequence"),
        ({"dt": 0.01, "obstacle": [{"kind": "plane", "point": [0, -1], "normal": "up"}]}, "obstacle[0].normal", "invalid type: string"),
        ({"dt": 0.01, "motion": [{"nodes": [1], "dofs": ["x"], "velocity": [0.0, 0.1]}]}, "motion[0].dofs", "expected a string"),
    ],
)
def test_a_wrong_type_names_its_keyword(settings, keyword, expected):
    with pytest.raises(sn.InputError) as caught:
        sn.Simulation(pendulum(), **settings)
    message = str(caught.value)
    assert message.startswith(f"keyword `{keyword}"), message
    assert expected in message, message


def test_a_wrong_type_in_a_network_keyword_names_it():
    with pytest.raises(sn.InputError, match=r"^keyword `gravity`"):
        sn.Network(positions=[[0.0, 0.0], [1.0, 0.0]], springs=[[0, 1, 100.0]], fixed=[0], gravity=["down", 0.0])


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, np.float64("nan")])
def test_a_nan_or_infinite_setting_is_refused_at_its_keyword(bad):
    with pytest.raises(sn.InputError, match=r"^keyword `dt`: (nan|inf|-inf) is not a finite number; give a finite value"):
        sn.Simulation(pendulum(), dt=bad)
    with pytest.raises(sn.InputError, match=r"^keyword `beta`: .* is not a finite number"):
        sn.Simulation(pendulum(), method="newmark", dt=0.01, beta=bad)
    with pytest.raises(sn.InputError, match=r"^keyword `obstacle\[0\]\.point\[1\]`: .* is not a finite number"):
        sn.Simulation(pendulum(), dt=0.01, obstacle=[{"kind": "plane", "point": [0.0, bad], "normal": [0.0, 1.0]}])


def test_a_validated_setting_names_the_python_keyword_not_the_toml_key():
    with pytest.raises(sn.InputError) as caught:
        sn.Simulation(pendulum(), dt=-0.01)
    assert "keyword `dt`" in str(caught.value), str(caught.value)


@pytest.mark.parametrize("n", [2.5, "2", True, None])
def test_step_refuses_a_count_that_is_not_a_whole_number(n):
    sim = sn.Simulation(pendulum(), dt=0.01)
    with pytest.raises(sn.InputError, match=r"^step: n = .*: give a whole number ≥ 0 \(an int\)"):
        sim.step(n)
    assert sim.steps == 0


def test_step_refuses_a_negative_count_and_takes_a_numpy_integer():
    sim = sn.Simulation(pendulum(), dt=0.01)
    with pytest.raises(sn.InputError, match=r"^step: n = -1: give a whole number ≥ 0$"):
        sim.step(-1)
    sim.step(np.int64(3))
    assert sim.steps == 3
    sim.step(0)
    assert sim.steps == 3


@pytest.mark.parametrize("every, right", [(0, "≥ 1$"), (-1, "≥ 1$"), (1.5, r"≥ 1 \(an int\)")])
def test_every_must_be_a_whole_number_of_at_least_one(every, right):
    sim = sn.Simulation(pendulum(), dt=0.01)
    with pytest.raises(sn.InputError, match=rf"^every = {every}: give a whole number {right}"):
        sim.run(0.05, every=every)
    assert sim.steps == 0
    with pytest.raises(sn.InputError, match=rf"^every = {every}: give a whole number {right}"):
        sn.Simulation(pendulum(), dt=0.01, every=every)
    result = sim.run(0.05, every=2)
    assert result.t.tolist() == pytest.approx([0.0, 0.02, 0.04, 0.05], abs=1e-12)


@pytest.mark.parametrize("fixed", [True, 0, "0", [0.5], [None]])
def test_fixed_must_be_a_list_of_node_indices(fixed):
    with pytest.raises(sn.InputError, match=r"^fixed.*give .*0-based node indices.*e\.g\. fixed=\[0, 3\]"):
        sn.Network(positions=[[0.0, 0.0], [1.0, 0.0]], springs=[[0, 1, 100.0]], fixed=fixed)


def test_fixed_takes_lists_tuples_arrays_and_whole_floats_alike():
    for fixed in ([1], (1,), np.array([1]), np.array([1.0]), [np.int32(1)]):
        net = sn.Network(positions=[[0.0, 0.0], [1.0, 0.0]], springs=[[0, 1, 100.0]], fixed=fixed)
        assert net.fixed == [1]
