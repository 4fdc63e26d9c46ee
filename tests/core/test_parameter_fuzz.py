"""Fuzz: over a thousand parameter sets, drawn inside and just outside their
documented ranges from the parameter metadata (tests/parameter_fuzz.py),
through FishParameters and the preset loader. Each set is accepted with
exactly the values drawn, or refused with a ParameterError or PresetError
naming a parameter that is outside its range; no other exception escapes.
(The bake operator: tests/blender/test_bake_fuzz.py.)"""

import pytest

import parameter_fuzz as fuzz
from lifefish_addon.core import parameters, presets


@pytest.mark.slow
def test_every_drawn_set_is_accepted_as_drawn_or_refused_naming_a_parameter(tmp_path):
    accepted, refused_outside = 0, set()
    for index in range(fuzz.CASES):
        values = fuzz.draw_case(index, parameters)
        try:
            result = fuzz.through_core(index, values, tmp_path, parameters, presets)
        except Exception as error:
            error.add_note(f"fuzz case {index}: {values}")
            raise
        if result is None:
            refused_outside |= fuzz.outside_fields(values, parameters)
        else:
            accepted += 1
    # The draws reach both outcomes, and every field that has a range is
    # drawn outside it in some refused set.
    assert 0.3 * fuzz.CASES < accepted < 0.5 * fuzz.CASES
    assert refused_outside == {spec.name for spec in parameters.parameter_fields()
                               if fuzz._can_be_outside(spec, parameters)}
