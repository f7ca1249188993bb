"""Size and time of the rotor's state save and restore (the trim's finite differences use them).
Prints one JSON object.

    python benchmarks/bench_state.py [--repeats N]

The rotor of the default forward system (orchestrator/systems/uh60a_rotor_forward.toml: 4 blades,
12 stations, 10 elements, 8 modes, Leishman-Beddoes unsteady airloads) after 20 steps of 2 deg.
Reported, each the minimum over ``repeats`` (the machine is shared; the minimum is the least
disturbed): ``get_state`` and ``set_state`` in the same instance (a rollback), ``set_state`` into
a freshly built instance (rebuilds the blade basis at the start collective), the serialised blob
(``state_format.encode_state`` / ``decode_state``, what fmi2SerializeFMUstate writes), and, for
comparison, the deep copy of the instance's attributes that ``get_state`` used to be and its pickle.
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import pickle
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fmus.common.state_format import decode_state, encode_state  # noqa: E402
from fmus.rotor.model import RotorModel  # noqa: E402
from orchestrator.commands.run import SYSTEMS_DIR  # noqa: E402


def best(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=50)
    args = ap.parse_args()
    system = tomllib.loads((SYSTEMS_DIR / "uh60a_rotor_forward.toml").read_text())
    params = system["components"]["rotor"]["parameters"]
    controls = system["components"]["rotor"]["inputs"]
    blades, stations = system["system"]["blades"], system["system"]["stations"]
    make = lambda: RotorModel(blades=blades, stations=stations, **params)  # noqa: E731
    rotor = make()
    u = np.zeros(len(rotor.input_names()))
    u[:3] = [controls["theta0"], controls["theta1c"], controls["theta1s"]]
    u[3] = -81.7 * math.cos(math.radians(8.0))          # hub moving forward (x_S aft), shaft 8 deg forward
    u[5] = -81.7 * math.sin(math.radians(8.0))
    u[15:18] = [0.0, 0.0, -9.81]
    u[18:] = 5.0
    rotor.set_inputs(u)
    h = math.radians(2.0) / 27.0
    for k in range(20):
        rotor.step(k * h, h)
    state = rotor.get_state()
    blob = encode_state("guid", "helicosim_rotor", {"blades": blades, "stations": stations}, state)
    fresh_times = []
    for _ in range(3):
        fresh = make()
        t0 = time.perf_counter()
        fresh.set_state(state)
        fresh_times.append(time.perf_counter() - t0)
    legacy = {k: v for k, v in vars(rotor).items() if k not in {"_variables", "blade", "main_rotor"}}
    result = {
        "system": "uh60a_rotor_forward rotor: 4 blades, 12 stations, 10 elements, 8 modes, L-B unsteady",
        "repeats": args.repeats,
        "state_entries": len(state),
        "state_bytes": int(sum(v.nbytes for v in state.values() if isinstance(v, np.ndarray))),
        "get_state_ms": round(best(rotor.get_state, args.repeats) * 1e3, 4),
        "set_state_ms": round(best(lambda: rotor.set_state(state), args.repeats) * 1e3, 4),
        "set_state_fresh_instance_s": round(min(fresh_times), 4),
        "serialised_bytes": len(blob),
        "encode_ms": round(best(lambda: encode_state("guid", "helicosim_rotor", {}, state), args.repeats) * 1e3, 4),
        "decode_ms": round(best(lambda: decode_state(blob), args.repeats) * 1e3, 4),
        "former_deepcopy_state": {
            "pickle_bytes": len(pickle.dumps(copy.deepcopy(legacy))),
            "deepcopy_ms": round(best(lambda: copy.deepcopy(legacy), args.repeats) * 1e3, 4),
        },
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
