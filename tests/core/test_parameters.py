"""Validation of fish parameters: every error names the parameter and why."""

import math

import pytest

import numpy as np

from lifefish_addon.core.parameters import (GROUPS, FishParameters, ParameterArrays,
                                            ParameterError, fields_in_group, from_dict,
                                            parameter_fields)


def test_defaults_are_valid():
    FishParameters().validate()


def test_every_parameter_is_documented_in_a_group():
    for spec in parameter_fields():
        meta = spec.metadata
        assert meta["group"] in GROUPS, spec.name
        assert meta["doc"] and meta["unit"] is not None, spec.name
    grouped = sum(len(list(fields_in_group(group))) for group in GROUPS)
    assert grouped == len(parameter_fields())


@pytest.mark.parametrize("changes, message", [
    ({"mass_kg": -1.0}, r"mass_kg: must be greater than 0 kg, got -1"),
    ({"mass_kg": 0.0}, r"mass_kg: must be greater than 0"),
    ({"body_length_m": math.nan}, r"body_length_m: must be finite, got nan"),
    ({"force_n": math.inf}, r"force_n: must be finite"),
    ({"module_duration_s": (0.2, 0.0, 0.5, 0.3)},
     r"module_duration_s: entry 1 \(natural slowdown\): must be greater than 0"),
    ({"module_duration_jitter": (0.2, 0.2, 1.5, 0.2)},
     r"module_duration_jitter: entry 2 \(cruise\): must be at most 0.95"),
    ({"module_duration_s": (0.2, 0.3)}, r"module_duration_s: must have 4 entries"),
    ({"tail_amplitude": (1.0, 0.1, math.nan, 0.1)},
     r"tail_amplitude: entry 2 \(cruise\): must be finite"),
    ({"glide_time_constant_s": -0.8}, r"glide_time_constant_s: must be greater than 0"),
    ({"slowdown_translational_gain": 0.5},
     r"slowdown_translational_gain: must be at least 1"),
    ({"slowdown_rotational_gain": 20.0}, r"slowdown_rotational_gain: must be at most 10"),
    ({"kick_drag_gain": 0.0}, r"kick_drag_gain: must be greater than 0"),
    ({"phi_deflection_rad": 4.0}, r"phi_deflection_rad: must be at most 3.14159"),
    ({"force_n": "strong"}, r"force_n: must be a number, got str"),
    ({"force_n": True}, r"force_n: must be a number, got bool"),
    ({"body_length_m": None}, r"body_length_m: a value is required"),
    ({"free_transition": ((1, 0, 0),) * 3}, r"free_transition: must be 4x4"),
    ({"free_transition": ((1, 0, 0, 0),) * 3}, r"free_transition: must be a square"),
    ({"free_transition": ((0.5, 0.5, 0, 0), (0.2, 0.2, 0.2, 0.2),
                          (1, 0, 0, 0), (1, 0, 0, 0))},
     r"free_transition: row 1 \(natural slowdown\) sums to 0.8, not 1"),
    ({"target_transition": ((1.5, -0.5, 0, 0),) + ((1, 0, 0, 0),) * 3},
     r"target_transition: row 0 \(acceleration\) has a negative probability"),
    ({"target_transition": ((math.nan, 1, 0, 0),) + ((1, 0, 0, 0),) * 3},
     r"target_transition: row 0 \(acceleration\) contains a value that is not finite"),
    ({"free_transition": "identity"}, r"free_transition: must be a 4x4 matrix"),
    ({"initial_distribution": (0.5, 0.5, 0.5, 0.5)},
     r"initial_distribution: sums to 2, not 1"),
    ({"initial_distribution": (1.0, 0.0)}, r"initial_distribution: must have 4"),
])
def test_invalid_values_are_refused_with_the_reason(changes, message):
    with pytest.raises(ParameterError, match=message):
        FishParameters().replace(**changes)


def test_unknown_parameter_is_refused():
    with pytest.raises(ParameterError, match="unknown parameter.*: speed"):
        from_dict({"speed": 1.0})


def test_optional_fin_coefficient_may_be_empty():
    fish = FishParameters().replace(fin_phase_coefficient_rad_per_m=None)
    assert fish.fin_phase_rate_rad_per_m == pytest.approx(
        2 * math.pi / (fish.stride_coefficient * fish.body_length_m))


def test_vectors_hold_one_value_per_module():
    fish = FishParameters().replace(module_duration_s=[0.1, 0.2, 0.3, 0.4])
    assert fish.module_duration_s == (0.1, 0.2, 0.3, 0.4)
    for spec in parameter_fields():
        if spec.metadata["kind"] == "module vector":
            assert len(getattr(FishParameters(), spec.name)) == 4, spec.name


def test_stacked_parameters_keep_every_fish_and_module():
    one = FishParameters()
    two = one.replace(module_duration_s=(0.1, 0.2, 0.3, 0.4), force_n=0.02,
                      fin_phase_coefficient_rad_per_m=7.0)
    stacked = ParameterArrays([one, two])
    assert stacked.count == 2
    np.testing.assert_array_equal(stacked.force_n, [one.force_n, 0.02])
    np.testing.assert_array_equal(stacked.module_duration_s[1], [0.1, 0.2, 0.3, 0.4])
    assert stacked.transitions.shape == (2, 2, 4, 4)
    np.testing.assert_array_equal(stacked.transitions[0, 1], one.target_transition)
    assert np.isnan(stacked.fin_phase_coefficient_rad_per_m[0])
    np.testing.assert_array_equal(stacked.fin_phase_rate_rad_per_m,
                                  [one.fin_phase_rate_rad_per_m, 7.0])


def test_round_trip_through_a_dict():
    fish = FishParameters().replace(force_n=0.001, body_length_m=0.04)
    assert from_dict(fish.to_dict()) == fish
