"""Parameters: thesis presets, validation messages, YAML round trips and YAML errors."""

import dataclasses
import math

import numpy as np
import pytest

from drake_hri.params import MultirotorParams, RotorParams, load_dataclass, save_dataclass


def test_presets_hold_the_thesis_tables():
    t21 = MultirotorParams.thesis_table_2_1()
    assert t21.mass_kg == 1.0 and t21.inertia_kgm2[:3] == (0.011549, 0.011368, 0.019444)
    assert {(r.k_f, r.k_m, r.arm_length_m) for r in t21.rotors} == {(1.6073e-5, 2.7988e-7, 0.315)}
    t31 = MultirotorParams.thesis_table_3_1()
    assert t31.mass_kg == 1.5 and t31.ring_radius_m == 0.34
    t41 = MultirotorParams.thesis_table_4_1()
    assert t41.mass_kg == 2.6 and t41.inertia_kgm2[:3] == (0.0488, 0.0488, 0.0956)
    assert {(r.k_f, r.k_m, r.arm_length_m) for r in t41.rotors} == {(5.42e-5, 1.1e-6, 0.215)}
    t52 = MultirotorParams.thesis_table_5_2()
    assert t52.mass_kg == 2.925 and t52.inertia_kgm2[:3] == (0.099, 0.098, 0.191)
    assert {(r.k_f, r.k_m, r.arm_length_m) for r in t52.rotors} == {(1.27e-3, 2.45e-5, 0.355)}
    t61 = MultirotorParams.thesis_table_6_1()
    assert t61.mass_kg == 1.0 and {r.arm_length_m for r in t61.rotors} == {0.4}
    for params, alpha, beta in ((t52, 0.436332, 0.261799), (t61, 0.698132, 0.0872665)):
        # Configuration (b) of table 5.1: alpha and beta alternate, lambda_i = (i-1) pi/3, drag (-1)^i.
        assert [r.alpha_rad for r in params.rotors] == [alpha, -alpha] * 3
        assert [r.beta_rad for r in params.rotors] == [beta, -beta] * 3
        assert [r.spin for r in params.rotors] == [(-1) ** i for i in range(1, 7)]
        np.testing.assert_allclose([r.arm_angle_rad for r in params.rotors],
                                   [i * math.pi / 3 for i in range(6)])


@pytest.mark.parametrize("preset", MultirotorParams.PRESETS)
def test_yaml_round_trip(preset, tmp_path):
    params = MultirotorParams.preset(preset)
    path = tmp_path / "vehicle.yaml"
    params.to_yaml(path)
    assert MultirotorParams.from_yaml(filename=path) == params
    assert load_dataclass(MultirotorParams, data=save_dataclass(params)) == params


def _yaml(params):
    return params.to_yaml()


@pytest.mark.parametrize("old, new, match", [
    ("mass_kg: 1.0", "mass_kg: -1.0", r"mass_kg must be finite and > 0, got -1.0"),
    ("mass_kg: 1.0", "mass_kg: .nan", r"mass_kg must be finite and > 0, got nan"),
    ("mass_kg: 1.0", "masss_kg: 1.0", r"unknown to the schema"),
    ("gravity_mps2: 9.81\n", "", r"missing in the yaml data"),
    ("k_f: 1.6073e-05", "k_f: -1.6073e-05", r"RotorParams.k_f must be finite and > 0, got -1.6073e-05"),
    ("k_m: 2.7988e-07", "k_m: -2.7988e-07", r"RotorParams.k_m must be finite and >= 0, got -2.7988e-07"),
    ("spin: -1", "spin: 2", r"RotorParams.spin = 2: must be \+1 or -1"),
    # the YAML reader keeps the last of two equal keys without a word: refused, both lines named
    ("mass_kg: 1.0\n", "mass_kg: 1.0\nmass_kg: 2.0\n",
     r"MultirotorParams from YAML data:\d+:1: key 'mass_kg' appears twice in one mapping \(first at line \d+\)"),
])
def test_bad_yaml_is_refused_naming_the_field(old, new, match):
    text = _yaml(MultirotorParams.thesis_table_2_1())
    assert old in text
    with pytest.raises(ValueError, match=match):
        MultirotorParams.from_yaml(data=text.replace(old, new, 1))


def test_bad_values_are_refused_naming_field_value_and_range():
    q = MultirotorParams.thesis_table_2_1()
    with pytest.raises(ValueError, match=r"inertia_kgm2 .* positive definite"):
        dataclasses.replace(q, inertia_kgm2=(0.01, 0.01, -0.02, 0, 0, 0))
    with pytest.raises(ValueError, match="triangle inequality"):
        dataclasses.replace(q, inertia_kgm2=(0.01, 0.01, 0.05, 0, 0, 0))
    with pytest.raises(ValueError, match="need at least 4"):
        dataclasses.replace(q, rotors=q.rotors[:3])
    with pytest.raises(ValueError, match=r"mass_kg must be finite and > 0, got 0.0"):
        dataclasses.replace(q, mass_kg=0.0)
    with pytest.raises(ValueError, match=r"arm_length_m must be finite and > 0, got 0.0"):
        dataclasses.replace(q.rotors[0], arm_length_m=0.0)
    with pytest.raises(ValueError, match=r"alpha_rad = 1.6.*\(-pi/2, pi/2\)"):
        dataclasses.replace(q.rotors[0], alpha_rad=1.6)
    with pytest.raises(ValueError, match=r"u_max = -1.0: must be > u_min"):
        dataclasses.replace(q.rotors[0], u_max=-1.0)
    with pytest.raises(ValueError, match=r"k_f must be finite, got inf"):
        dataclasses.replace(q.rotors[0], k_f=math.inf)
    with pytest.raises(ValueError, match="unknown; allowed"):
        MultirotorParams.preset("thesis_table_9_9")


def test_params_are_frozen():
    q = MultirotorParams.thesis_table_2_1()
    with pytest.raises(dataclasses.FrozenInstanceError):
        q.mass_kg = 2.0


def test_with_tilts_and_bounds_make_validated_copies():
    h = MultirotorParams.thesis_table_5_2()
    flat = h.with_tilts(0.0, 0.0)
    assert all(r.alpha_rad == 0.0 and r.beta_rad == 0.0 for r in flat.rotors)
    lifted = h.with_rotor_bounds(u_min=-1e4)
    np.testing.assert_array_equal(lifted.u_min, -1e4)
    np.testing.assert_array_equal(lifted.u_max, h.u_max)
    with pytest.raises(ValueError, match="must be > u_min"):
        h.with_rotor_bounds(u_min=1e9)


def test_rotor_params_type_is_checked():
    q = MultirotorParams.thesis_table_2_1()
    with pytest.raises(ValueError, match=r"rotors\[1\]"):
        dataclasses.replace(q, rotors=(q.rotors[0], "rotor", q.rotors[2], q.rotors[3]))
    assert isinstance(q.rotors[0], RotorParams)
