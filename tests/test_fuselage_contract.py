"""Fuselage component contract and bad input (fmus/fuselage/model.py, definition.py).

Reference: the component contract of docs/design.md, section 3 / fmus/common/component.py and the list of
bad inputs (unknown parameter, out-of-range value, NaN input, missing file): each must raise an error that
names the parameter or key, the value and what is allowed. These are exact (string and equality) checks.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from fmus.common.component import InputError, ParameterError
from fmus.common.config import ConfigError, data_dir
from fmus.fuselage.definition import load_definition
from fmus.fuselage.model import FuselageModel

DATA = data_dir() / "uh60a"


def test_variables_order_units_and_starts():
    model = FuselageModel(mode="prescribed", airspeed=12.5, pitch=0.02, altitude=300.0)
    variables = model.variables()
    causalities = [v.causality for v in variables]
    n_par, n_in = causalities.count("parameter"), causalities.count("input")
    assert causalities == ["parameter"] * n_par + ["input"] * n_in + ["output"] * (len(variables) - n_par - n_in)
    assert model.input_names() == ["hub.F[1]", "hub.F[2]", "hub.F[3]", "hub.M[1]", "hub.M[2]", "hub.M[3]",
                                   "tail.theta0", "attitude.pitch", "attitude.roll", "main_rotor.v0",
                                   "main_rotor.beta1c", "main_rotor.theta0"]
    # the attitude inputs start at the attitude parameters, so an unconnected input holds them
    assert model.input_starts()[7:9].tolist() == [0.02, 0.0]
    outputs = model.output_names()
    head = ["u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "x_n", "y_e", "z_d"]
    assert outputs[:12] == head
    for base in ("hub.v", "hub.omega", "hub.a", "hub.alpha", "hub.g", "residual.F", "residual.M"):
        assert [f"{base}[{i}]" for i in (1, 2, 3)] == outputs[outputs.index(f"{base}[1]"):outputs.index(f"{base}[1]") + 3]
    starts = {v.name: v.start for v in variables if v.causality == "parameter"}
    assert starts["mode"] == "prescribed" and starts["airspeed"] == 12.5 and starts["altitude"] == 300.0
    assert {v.name: v.type for v in variables}["definition"] == "String"
    for v in variables:
        assert v.description, v.name
        assert v.unit or v.type == "String" or v.name in ("tail.lambda_i",), v.name
    # Every parameter variable is a constructor keyword that rebuilds the same object (array
    # parameters foo[i] as one keyword foo, as the FMU slave passes them).
    cg = [starts.pop(f"gross_cg[{i}]") for i in (1, 2, 3)]
    rebuilt = FuselageModel(**starts, gross_cg=cg)
    assert [v.start for v in rebuilt.variables()] == [v.start for v in variables]
    assert len(model.outputs()) == len(outputs)


def test_get_state_set_state_rolls_back():
    model = FuselageModel(airspeed=50.0, pitch=-0.02)
    model.set_inputs(np.concatenate([[0.0, 0.0, -60000.0, 0.0, 0.0, 0.0, 0.1], model.input_starts()[7:]]))
    model.initialize(0.0)
    model.step(0.0, 0.01)
    saved = model.get_state()
    model.step(0.01, 0.01)
    first = model.outputs()
    model.set_state(saved)
    model.step(0.01, 0.01)
    np.testing.assert_array_equal(model.outputs(), first)


def test_unknown_parameter():
    with pytest.raises(ParameterError, match=r"unknown parameter 'air_speed'.*allowed parameters are .*airspeed"):
        FuselageModel(air_speed=10.0)


@pytest.mark.parametrize("kw, pattern", [
    (dict(airspeed=-1.0), r"parameter airspeed = -1.0 is not allowed: must be a number in \[0, 150\] m/s"),
    (dict(pitch=math.nan), r"parameter pitch = nan is not allowed"),
    (dict(altitude=30000.0), r"parameter altitude = 30000.0 .* \[-500, 20000\] m"),
    (dict(mode="hover"), r"parameter mode = 'hover' is not allowed: must be one of 'free', 'prescribed'"),
    (dict(stabilator_incidence=1.0), r"parameter stabilator_incidence = 1.0 is not allowed: must be in \[-0.139626, 0.680678\]"),
    (dict(max_substep=0.0), r"parameter max_substep = 0.0"),
    (dict(turn_rate="fast"), r"parameter turn_rate = 'fast'"),
])
def test_out_of_range_parameters(kw, pattern):
    with pytest.raises(ParameterError, match=pattern):
        FuselageModel(**kw)


def test_unreachable_flight_path():
    with pytest.raises(ParameterError, match=r"parameter flight_path_angle = 1.0 is not allowed with pitch"):
        FuselageModel(mode="prescribed", flight_path_angle=1.0, pitch=0.0, roll=1.4)


def test_nan_input_names_the_input():
    model = FuselageModel()
    with pytest.raises(InputError, match=r"inputs \['hub.F\[2\]'\] are not finite"):
        model.set_inputs(np.concatenate([[0.0, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0], model.input_starts()[7:]]))


def test_missing_definition_file(tmp_path):
    missing = tmp_path / "nowhere.toml"
    with pytest.raises(ParameterError, match=r"parameter definition = .*nowhere.toml.*does not exist"):
        FuselageModel(definition=str(missing))


def variant(tmp_path, old: str, new: str) -> str:
    text = (DATA / "uh60a.toml").read_text()
    text = re.sub(r'= "([A-Za-z0-9_]+\.(?:csv|toml))"', lambda m: f'= "{(DATA / m.group(1)).as_posix()}"', text)
    assert old in text, old
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    return str(path)


@pytest.mark.parametrize("old, new, pattern", [
    ("cant_deg = 20.0", "cant_angle = 20.0", r"\[tail_rotor\]: unknown key 'cant_angle'; allowed keys are"),
    ("cant_deg = 20.0", "cant_deg = 200.0", r"\[tail_rotor\] cant_deg = 200.0: must be a number in \[-90, 90\] deg"),
    ("radius = 1.6764", 'radius = "5.5 ft"', r"\[tail_rotor\] radius = '5.5 ft': must be a number in \(0, 10\] m"),
    ("gross_mass = 7257.47792", "gross_mass = -1.0", r"\[mass\] gross_mass = -1.0: must be a number in \(0, 1e\+06\] kg"),
    ("ixx = 6316.755821", "", r"\[mass\]: missing key 'ixx'"),
    ("[interference]", "[interferences]", r"unknown section \[interferences\]"),
    ('rotation = "top_blade_forward"', 'rotation = "clockwise"', r"rotation = 'clockwise': must be one of"),
    ("location = [17.78, 0.0, 6.1976]", "location = [17.78, 6.1976]", r"three numbers \[FS, BL, WL\] in m"),
])
def test_definition_errors_name_key_value_and_range(tmp_path, old, new, pattern):
    path = variant(tmp_path, old, new)
    with pytest.raises(ConfigError, match=pattern):
        load_definition(path)
    with pytest.raises(ParameterError, match=r"parameter definition = .*" + pattern):
        FuselageModel(definition=path)


def test_definition_missing_table_file(tmp_path):
    path = variant(tmp_path, "empennage_aero_genhel.csv", "empennage_missing.csv")
    with pytest.raises(ConfigError, match=r"\[stabilator\] table = .*empennage_missing.csv.*does not exist"):
        load_definition(path)


def test_shipped_definition_values():
    """uh60a.toml against its sources (SOURCES.md): blade-less mass 6791.366 kg at FS 359.150 / WL 243.615 in,
    hub 0.455 m ahead of and 1.813 m above it, 3 deg shaft tilt, tail rotor 9.470 m aft."""
    d = load_definition()
    assert abs(d.mass - 6791.3664) < 1e-3
    np.testing.assert_allclose(d.cg_station / 0.0254, [359.1496, 0.0, 243.6153], atol=1e-3)
    np.testing.assert_allclose(d.hub_position, [0.45465, 0.0, -1.81317], atol=1e-5)
    assert abs(d.shaft_tilt - math.radians(3.0)) < 1e-15
    np.testing.assert_allclose(d.tail_rotor.data.location, [-9.47040, 0.3556, -2.05955], atol=1e-5)
    assert d.inertia[0, 2] == -2551.649379
    assert d.main_rotor.blade == DATA / "uh60a_blade.toml"
