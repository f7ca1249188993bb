"""Declared state of the three models: complete, exact and checked (fmus/common/state_format.py).

What must hold (docs/design.md section 3, rollback and trim warm starts): for the fuselage, the
inflow and the rotor (modal, physical and rigid blades; unsteady and quasi-steady airloads),
``get_state``, some steps, ``set_state``, the same steps again gives bit-identical outputs; a
state restored into a freshly built instance with the same parameters resumes bit for bit too
(the reference is the uninterrupted run itself: exact equality, no tolerance, since the same
float64 operations run in the same order). The state is flat numpy arrays and strings that match
the instance's declaration; a state that does not match is refused with ``StateError`` before
anything changes.
"""
import math

import numpy as np
import pytest

from fmus.common.state_format import StateError
from fmus.fuselage.model import FuselageModel
from fmus.inflow.model import InflowModel
from fmus.rotor.model import RotorModel

H = math.radians(2.0) / 27.0


def fuselage_inputs(k, model):
    phase = np.arange(7) * 0.7
    mean = np.array([0.0, 0.0, 7.0e4, 0.0, 0.0, -2.0e4, 0.12])
    u = model.input_starts()            # attitude and main-rotor inputs at their start values, varied too
    u[:7] = mean + np.array([500.0, 300.0, 2000.0, 400.0, 900.0, 600.0, 0.01]) * np.sin(0.3 * k + phase)
    u[7:] += np.array([0.002, -0.001, 5.0, 0.01, 0.2])[: u.size - 7] * np.sin(0.2 * k)
    return u


def inflow_inputs(k, model):
    b, s = model.blades, model.stations
    psi = 27.0 * k * H + 2 * np.pi * np.arange(b) / b
    loads = 3000.0 * np.linspace(0.3, 1.0, s)[None, :] ** 2 * (1 + 0.3 * np.sin(psi))[:, None]
    hub_v = [-40.0 * math.cos(0.05 * k), -40.0 * math.sin(0.05 * k), -2.0]    # the wind turns: wake rotation
    return np.concatenate([loads.ravel(), psi, hub_v])


def rotor_inputs(k, model):
    u = np.zeros(len(model.input_names()))
    u[:3] = [0.2 + 0.01 * math.sin(0.7 * k), 0.03, -0.05]
    u[3:6] = [-60.0, 0.0, -3.0]
    u[15:18] = [0.0, 0.0, -9.81]
    u[18:] = 8.0 + 0.5 * np.sin(k + np.arange(u.size - 18))
    return u


def run(model, drive, first, last):
    out = []
    for k in range(first, last):
        model.set_inputs(drive(k, model))
        model.step(k * H, H)
        out.append(model.outputs().copy())
    return np.array(out)


def assert_resumes_exactly(make, drive, settle=3, replay=6):
    """Rollback in the same instance and restore into a fresh one both repeat the run bit for bit."""
    model = make()
    model.initialize(0.0)
    run(model, drive, 0, settle)
    saved = model.get_state()
    decl = model.state_declaration()
    assert list(saved) == list(decl)
    for name, value in saved.items():          # plain data only, as declared
        spec = decl[name]
        assert isinstance(value, str) if spec.kind == "str" else \
            (type(value) is np.ndarray and value.shape == spec.shape and value.dtype == np.dtype(spec.kind)), name
    reference = run(model, drive, settle, settle + replay)
    model.set_state(saved)
    np.testing.assert_array_equal(run(model, drive, settle, settle + replay), reference)
    fresh = make()
    fresh.set_state(saved)
    np.testing.assert_array_equal(run(fresh, drive, settle, settle + replay), reference)
    # the saved dict is not aliased by the instances it was restored into
    again = make()
    again.set_state(saved)
    np.testing.assert_array_equal(run(again, drive, settle, settle + replay), reference)
    return model, saved


@pytest.mark.parametrize("params", [
    {"mode": "free", "airspeed": 60.0, "pitch": -0.05, "altitude": 500.0},
    {"mode": "prescribed", "airspeed": 40.0, "turn_rate": 0.1, "roll": 0.3, "altitude": 200.0},
])
def test_fuselage_resumes_exactly(params):
    assert_resumes_exactly(lambda: FuselageModel(**params), fuselage_inputs)


@pytest.mark.parametrize("params", [{"model": "peters-he", "highest_harmonic": 4}, {"model": "pitt-peters"},
                                    {"model": "uniform"}])
def test_inflow_resumes_exactly(params):
    assert_resumes_exactly(lambda: InflowModel(blades=4, stations=6, **params), inflow_inputs)


ROTOR = dict(blades=4, stations=8, blade_elements=6)


@pytest.mark.parametrize("params", [
    {"blade_basis": "modal"}, {"blade_basis": "physical"}, {"blade_basis": "rigid"},
    {"blade_basis": "modal", "aerodynamics": "quasi-steady"},
    {"blade_basis": "physical", "aerodynamics": "quasi-steady", "shed_wake": 1},
    {"blade_basis": "modal", "shed_wake": 1, "substeps": 2},
])
def test_rotor_resumes_exactly(params):
    _, saved = assert_resumes_exactly(lambda: RotorModel(**ROTOR, **params), rotor_inputs)
    assert ("lb.x" in saved) == (params.get("aerodynamics", "unsteady") == "unsteady")
    # the physical basis refreshes its tangent in the first step: a per-blade inverse is restored
    assert int(saved["integrator.factor_kind"]) == (2 if params["blade_basis"] == "physical" else
                                                    0 if params["blade_basis"] == "rigid" else 1)


def test_rotor_resumes_exactly_across_tangent_refreshes():
    """A tight Newton tolerance and a collective step make the modal integrator refresh its iteration
    matrices (per blade) mid-run: saved before the first refresh and after it, the run repeats."""
    def drive(k, model):
        u = rotor_inputs(k, model)
        u[0] = 0.3 if k >= 4 else 0.2
        return u

    # (the lift to the tip and no swashplate phase of the run this refresh pattern was found on)
    make = lambda: RotorModel(**ROTOR, blade_basis="modal", newton_tolerance=1e-12, tip_loss_factor=1.0,  # noqa: E731
                              swashplate_phase=0.0)
    model, saved = assert_resumes_exactly(make, drive, settle=5, replay=6)
    assert int(saved["integrator.factor_kind"]) == 1 and model._integrator.tangent_refreshes >= 1
    model, saved = assert_resumes_exactly(make, drive, settle=8, replay=4)
    assert int(saved["integrator.factor_kind"]) == 2 and int(saved["integrator.tangent_refreshes"]) >= 1


def test_rotor_state_before_the_first_step_restarts_the_same_way():
    make = lambda: RotorModel(**ROTOR)  # noqa: E731
    model = make()
    model.set_inputs(rotor_inputs(0, model))
    blank = model.get_state()
    assert not bool(blank["started"])
    reference = run(model, rotor_inputs, 0, 4)
    model.set_state(blank)
    np.testing.assert_array_equal(run(model, rotor_inputs, 0, 4), reference)


def test_a_state_that_does_not_fit_is_refused_and_changes_nothing():
    modal = RotorModel(**ROTOR, blade_basis="modal")
    physical = RotorModel(**ROTOR, blade_basis="physical")
    run(modal, rotor_inputs, 0, 2)
    run(physical, rotor_inputs, 0, 2)
    before = physical.get_state()
    with pytest.raises(StateError, match=r"'blade.x': shape \(4, \d+\), but this instance declares"):
        physical.set_state(modal.get_state())
    quasi = RotorModel(**ROTOR, blade_basis="physical", aerodynamics="quasi-steady")
    with pytest.raises(StateError, match=r"not declared by this instance \['lb\."):
        quasi.set_state(physical.get_state())
    bad = dict(before, start_collective=np.array(3.0))
    with pytest.raises(StateError, match="start_collective"):
        RotorModel(**ROTOR, blade_basis="physical").set_state(bad)
    with pytest.raises(StateError, match="factor_kind"):
        physical.set_state(dict(before, **{"integrator.factor_kind": np.array(5, dtype=np.int64)}))
    after = physical.get_state()
    assert all(np.array_equal(before[k], after[k]) for k in before)
    with pytest.raises(StateError, match="float32"):
        FuselageModel().set_state(dict(FuselageModel().get_state(), state=np.zeros(13, np.float32)))
