"""Generic pythonfmu co-simulation slave for any ``ComponentModel`` (DESIGN.md sections 2, 5, 9).

A component's ``slave.py`` subclasses ``ModelSlave`` and names its model class; everything else
is here, once:

- the variables of the model (``model.variables()``) are registered in their order, with Real
  variables first so that a value reference is an index into one float64 array;
- ``get_real``/``set_real`` are vectorised over that array (pythonfmu's default loops in Python
  per variable; see shared/references/fmi_toolchain.md, "Per-call cost");
- parameters set by the host during initialisation are collected and the model is rebuilt with
  them in ``exit_initialization_mode`` (array parameters ``foo[i]`` map to keyword ``foo``);
- every exception inside the FMI calls is caught, logged through the FMI logger with its
  message, and turned into a non-fatal status (pythonfmu maps a ``False`` return of ``do_step``
  to fmi2Discard; an escaped exception would be fmi2Fatal, after which hosts tend to crash);
  NaN or infinite inputs are refused the same way;
- FMU state get/set uses the model's deep-copy state (pickled for serialisation), so rollback
  and trim warm starts work through ``fmi2GetFMUstate``/``fmi2SetFMUstate``.

Structural sizes (number of blades, stations) are fixed at build time: the build writes a
subclass with ``structural_sizes = {...}``.
"""
from __future__ import annotations

import ctypes
import pickle
import re
import sys
import traceback
from typing import Any, ClassVar

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Integer, Real, String

from .config import use_fmu_resources

_ARRAY_NAME = re.compile(r"^(?P<base>[A-Za-z_][\w.]*)\[(?P<index>[\d,]+)\]$")


def _parameter_key(name: str) -> tuple[str, tuple[int, ...] | None]:
    m = _ARRAY_NAME.match(name)
    if m:
        return m.group("base"), tuple(int(i) - 1 for i in m.group("index").split(","))
    return name, None


class ModelSlave(Fmi2Slave):
    """Base of the helicosim FMU slaves. Subclasses set ``model_class`` (a ComponentModel)."""

    model_class: ClassVar[type]
    structural_sizes: ClassVar[dict[str, int]] = {}
    model_name: ClassVar[str] = "helicosim_component"
    model_description: ClassVar[str] = ""
    compensate_pythonfmu_dict_release: ClassVar[bool] = False  # set by the script `helicosim build` writes

    author = "helicosim developers"
    license = "MIT"
    version = "0.1.0"

    def __init__(self, **kwargs: Any) -> None:
        # pythonfmu 0.7's C wrapper (findClass) releases one reference to the slave script
        # module's __dict__ that it never took, once per instantiation; the dict is then freed
        # under the module and the next instance fails ("module has no attribute ...") or the
        # process crashes. The generated script takes one reference at import (for the first
        # instance); each instance takes one for the next.
        if self.compensate_pythonfmu_dict_release:
            script_module = sys.modules.get(type(self).__module__)
            if script_module is not None:
                ctypes.pythonapi.Py_IncRef(ctypes.py_object(vars(script_module)))
        super().__init__(**kwargs)
        self._resources = kwargs.get("resources")
        use_fmu_resources(self._resources)   # this instance's own extraction (see config.use_fmu_resources)
        self.modelName = self.model_name
        self.description = self.model_description
        self._failure: str | None = None
        self.model = self.model_class(**self.structural_sizes)
        self._spec = self.model.variables()
        real = [v for v in self._spec if v.type == "Real"]
        other = [v for v in self._spec if v.type != "Real"]
        self._values = np.array([float(v.start) for v in real], dtype=float)
        self._other_values: dict[int, Any] = {}
        # inputs the host sets before initialisation ends keep its values; the others take the
        # start values of the model rebuilt with the host's parameters (they may depend on them)
        self._inputs_set_by_host: set[int] | None = set()
        self._input_vr = np.array([i for i, v in enumerate(real) if v.causality == "input"], dtype=int)
        self._output_vr = np.array([i for i, v in enumerate(real) if v.causality == "output"], dtype=int)
        self._parameter_vr = [i for i, v in enumerate(real) if v.causality == "parameter"]
        self._units = [v.unit for v in real]
        for i, v in enumerate(real):
            self.register_variable(Real(v.name, causality=self._causality(v), description=v.description,
                                        variability=self._variability(v),
                                        start=None if v.causality == "output" else float(v.start),
                                        getter=lambda i=i: float(self._values[i]),
                                        setter=lambda x, i=i: self._values.__setitem__(i, x)))
        for v in other:
            vr = len(self.vars)
            self._other_values[vr] = v.start
            cls = Integer if v.type == "Integer" else String
            self.register_variable(cls(v.name, causality=self._causality(v), description=v.description,
                                       variability=self._variability(v),
                                       start=None if v.causality == "output" else v.start,
                                       getter=lambda vr=vr: self._other_values[vr],
                                       setter=lambda x, vr=vr: self._other_values.__setitem__(vr, x)))
        self._real_spec = real
        self._other_spec = other
        self._time = 0.0

    # --- metadata helpers --------------------------------------------------------------------
    @staticmethod
    def _causality(v) -> Fmi2Causality:
        return {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
                "output": Fmi2Causality.output, "local": Fmi2Causality.local}[v.causality]

    @staticmethod
    def _variability(v) -> Fmi2Variability:
        if v.variability:
            return Fmi2Variability[v.variability]
        if v.causality == "parameter":
            return Fmi2Variability.fixed
        if v.type != "Real":
            return Fmi2Variability.discrete
        return Fmi2Variability.continuous

    def _fail(self, where: str, exc: BaseException) -> bool:
        self._failure = f"{where}: {type(exc).__name__}: {exc}"
        self.log(self._failure, Fmi2Status.error)
        self.log(traceback.format_exc(), Fmi2Status.error, "logAll")
        return False

    # --- lifecycle ---------------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._time = float(start_time)

    def exit_initialization_mode(self):
        try:
            use_fmu_resources(self._resources)   # the model is rebuilt here and reads its data
            params: dict[str, Any] = {}
            arrays: dict[str, dict[tuple[int, ...], Any]] = {}
            for i in self._parameter_vr:
                self._collect(self._real_spec[i].name, float(self._values[i]), params, arrays)
            for vr, value in self._other_values.items():
                v = self.vars[vr]
                if v.causality == Fmi2Causality.parameter:
                    self._collect(v.name, value, params, arrays)
            for base, items in arrays.items():
                shape = tuple(max(k[d] for k in items) + 1 for d in range(len(next(iter(items)))))
                arr = np.zeros(shape)
                for k, value in items.items():
                    arr[k] = value
                params[base] = arr
            self.model = self.model_class(**self.structural_sizes, **params)
            starts = getattr(self.model, "input_starts", None)
            if starts is not None and self._inputs_set_by_host is not None:
                keep = np.isin(self._input_vr, np.fromiter(self._inputs_set_by_host, dtype=int))
                self._values[self._input_vr[~keep]] = starts()[~keep]
            self._inputs_set_by_host = None
            self.model.initialize(self._time)
            self._values[self._output_vr] = self.model.outputs()
            self._failure = None
        except Exception as exc:  # the host gets a status, never a crash
            self._fail("exit_initialization_mode", exc)
            return False
        return True

    @staticmethod
    def _collect(name, value, params, arrays):
        base, index = _parameter_key(name)
        if index is None:
            params[base] = value
        else:
            arrays.setdefault(base, {})[index] = value

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._failure is not None:
            # sticky until set_state rolls back to a good state
            self.log(f"do_step refused: the component failed earlier ({self._failure})", Fmi2Status.error)
            return False
        try:
            self.model.set_inputs(self._values[self._input_vr])
            self.model.step(float(current_time), float(step_size))
            y = self.model.outputs()
            if not np.all(np.isfinite(y)):
                names = [self._real_spec[self._output_vr[i]].name for i in np.flatnonzero(~np.isfinite(y))[:5]]
                raise FloatingPointError(f"outputs {names} are not finite after the step at t = {current_time}")
            self._values[self._output_vr] = y
        except Exception as exc:
            self._fail(f"do_step(t={current_time:.6g}, h={step_size:.6g})", exc)
            return False
        return True

    # --- vectorised access (value reference = index for Real variables) ----------------------
    def get_real(self, vrs):
        return self._values[vrs].tolist()

    def set_real(self, vrs, values):
        self._values[vrs] = values
        if self._inputs_set_by_host is not None:       # only until initialisation ends
            self._inputs_set_by_host.update(int(v) for v in vrs)

    def get_integer(self, vrs):
        return [int(self._other_values[vr]) for vr in vrs]

    def set_integer(self, vrs, values):
        for vr, x in zip(vrs, values):
            self._other_values[vr] = int(x)

    def get_string(self, vrs):
        return [str(self._other_values[vr]) for vr in vrs]

    def set_string(self, vrs, values):
        for vr, x in zip(vrs, values):
            self._other_values[vr] = str(x)

    # --- state -------------------------------------------------------------------------------
    def _get_fmu_state(self):
        return {"model": self.model.get_state(), "values": self._values.copy(),
                "other": dict(self._other_values), "failure": self._failure}

    def _set_fmu_state(self, state):
        self.model.set_state(state["model"])
        self._values[:] = state["values"]
        self._other_values.update(state["other"])
        self._failure = state["failure"]

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return pickle.dumps(state)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        return pickle.loads(state)
