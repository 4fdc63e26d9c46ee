"""The parameter table's helpers, its checks on values that skip ``replace`` (fish built
directly, matrices checked on their own), stacking many fish, and scaling a fish."""

import math

import numpy as np
import pytest

from lifefish_addon.core.parameters import (DISTRIBUTION, MATRIX, MODULE_VECTOR, SCALAR,
                                            FishParameters, ParameterArrays, ParameterError,
                                            _param, field_kind,
                                            parameter_fields, validate_distribution,
                                            validate_transition_matrix, vector_field_names)

IDENTITY_4 = ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))


def test_a_parameter_field_without_options_has_empty_metadata():
    """A field given only its default, group, unit and doc: no symbol, equation or
    source, no bounds, an inclusive minimum, required, a plain number."""
    spec = _param(0.5, "body", "m", "A length")
    assert spec.default == 0.5
    assert dict(spec.metadata) == {
        "group": "body", "unit": "m", "doc": "A length", "symbol": "", "equation": "",
        "source": "", "minimum": None, "maximum": None, "exclusive_minimum": False,
        "optional": False, "kind": SCALAR}


def test_a_parameter_field_keeps_every_option_under_its_name():
    spec = _param((0.1, 0.2, 0.3, 0.4), "behaviour", "s", "Durations", symbol="T",
                  equation="3.2", source="a paper", minimum=0.0, maximum=2.0,
                  exclusive_minimum=True, optional=True, kind=MODULE_VECTOR)
    assert spec.default == (0.1, 0.2, 0.3, 0.4)
    assert dict(spec.metadata) == {
        "group": "behaviour", "unit": "s", "doc": "Durations", "symbol": "T",
        "equation": "3.2", "source": "a paper", "minimum": 0.0, "maximum": 2.0,
        "exclusive_minimum": True, "optional": True, "kind": MODULE_VECTOR}


def test_vector_field_names_are_the_distribution_and_the_per_module_vectors():
    names = vector_field_names()
    assert "initial_distribution" in names and "module_duration_s" in names
    expected = [spec.name for spec in parameter_fields()
                if spec.metadata["kind"] in (MODULE_VECTOR, DISTRIBUTION)]
    assert list(names) == expected
    assert all(field_kind(name) != MATRIX for name in names)
    assert all(len(getattr(FishParameters(), name)) == 4 for name in names)


def test_two_unknown_parameters_are_both_named():
    with pytest.raises(ParameterError, match=r"unknown parameter\(s\): sped, speed$"):
        FishParameters().replace(speed=1.0, sped=2.0)


@pytest.mark.parametrize("changes, message", [
    ({"force_n": "strong"}, r"^force_n: must be a number, got str 'strong'$"),
    ({"force_n": True}, r"^force_n: must be a number, got bool True$"),
    ({"module_duration_s": ("a", "b", "c", "d")},
     r"^module_duration_s: must be numbers arranged as a matrix or vector, got "),
    ({"initial_distribution": "uniform"},
     r"^initial_distribution: must be numbers arranged as a matrix or vector, got 'uniform'"),
    ({"free_transition": "identity"},
     r"^free_transition: must be numbers arranged as a matrix or vector, got 'identity'"),
])
def test_a_fish_built_directly_with_a_wrong_type_is_refused_by_name(changes, message):
    """Building the dataclass directly skips ``replace``'s conversion; validate still
    names the parameter and what is wrong with it."""
    with pytest.raises(ParameterError, match=message):
        FishParameters(**changes).validate()


def test_a_vector_that_is_not_numbers_is_refused_on_replace():
    with pytest.raises(ParameterError,
                       match=r"^module_duration_s: must be a list of 4 numbers, one per module"):
        FishParameters().replace(module_duration_s="fast")


@pytest.mark.parametrize("vector, message", [
    ((0.5, math.nan, 0.25, 0.25), r"^weights: contains a value that is not finite$"),
    ((1.5, -0.5, 0.0, 0.0), r"^weights: has a negative probability$"),
    (("a", "b", "c", "d"), r"^weights: must be numbers arranged as a matrix or vector"),
])
def test_a_distribution_is_refused_with_the_reason(vector, message):
    with pytest.raises(ParameterError, match=message):
        validate_distribution(vector, "weights")


def test_checks_called_without_a_name_say_what_they_checked():
    with pytest.raises(ParameterError, match=r"^distribution: sums to 2, not 1$"):
        validate_distribution((0.5, 0.5, 0.5, 0.5))
    with pytest.raises(ParameterError, match=r"^matrix: row 0 \(acceleration\) sums to 2"):
        validate_transition_matrix(((2, 0, 0, 0),) + IDENTITY_4[1:])


def test_stacked_parameters_are_float_arrays_even_for_whole_numbers():
    """A fish built directly from whole numbers (valid: validate takes ints) still
    stacks into float arrays."""
    fish = FishParameters(force_n=1, module_duration_s=(1, 1, 1, 1),
                          free_transition=IDENTITY_4, target_transition=IDENTITY_4)
    fish.validate()
    stacked = ParameterArrays([fish, fish])
    assert stacked.force_n.dtype == np.float64
    assert stacked.module_duration_s.dtype == np.float64
    assert stacked.transitions.dtype == np.float64
    np.testing.assert_array_equal(stacked.transitions[1, 0], np.eye(4))


def test_stacked_parameters_hold_the_matrices_only_as_transitions():
    stacked = ParameterArrays([FishParameters()])
    expected = {spec.name for spec in parameter_fields() if spec.metadata["kind"] != MATRIX}
    expected |= {"count", "transitions", "max_speed_m_s", "fin_phase_rate_rad_per_m"}
    assert set(vars(stacked)) == expected
    assert np.isnan(stacked.preferred_depth_fraction[0])


def test_a_fish_twice_as_long_scales_mass_area_force_and_turning_radius():
    """Mass s^3, wetted area s^2, force s^4, rotation radius sqrt(s), a hand-set fin
    coefficient 1/s; lengths in body lengths stay as they are."""
    fish = FishParameters().replace(fin_phase_coefficient_rad_per_m=40.0)
    big = fish.scaled_to_length(2 * fish.body_length_m)
    assert big.body_length_m == pytest.approx(2 * fish.body_length_m)
    assert big.mass_kg == pytest.approx(8 * fish.mass_kg)
    assert big.reference_area_m2 == pytest.approx(4 * fish.reference_area_m2)
    assert big.force_n == pytest.approx(16 * fish.force_n)
    assert big.rotation_radius_m == pytest.approx(math.sqrt(2) * fish.rotation_radius_m)
    assert big.fin_phase_coefficient_rad_per_m == pytest.approx(20.0)
    assert big.max_speed_body_lengths_per_s == fish.max_speed_body_lengths_per_s


@pytest.mark.parametrize("length", [0.0, -0.05, math.inf, math.nan, "0.1", None])
def test_scaling_to_a_length_that_is_not_positive_is_refused(length):
    fish = FishParameters().replace(fin_phase_coefficient_rad_per_m=40.0)
    with pytest.raises(ParameterError,
                       match=r"^body_length_m: must be greater than 0 m, got "):
        fish.scaled_to_length(length)
