"""Inflow steps per second (set_inputs + step + outputs, in-process) for 4 blades x 20 stations.

Cases: Peters-He at Q = 4 and Q = 12 (the benchmark the speed work reports), Pitt-Peters and uniform for
comparison, at the default communication step (2 deg of azimuth) and near the limit (4.5 deg),
in forward flight (mu = 0.3, the skew and mass flow change the matrices every step) with a
realistic azimuth-varying loading. Prints one JSON object with wall-clock and CPU-time rates
(single-threaded BLAS is recommended: OPENBLAS_NUM_THREADS=1; the matrices are at most 49 x 49).
"""
from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fmus.inflow.model import InflowModel  # noqa: E402

BLADES, STATIONS = 4, 20
RADIUS, OMEGA, RHO = 8.178, 27.0, 1.225


def _inputs(model: InflowModel, n_steps: int, h: float, mu: float = 0.3) -> np.ndarray:
    r = model.station_r / RADIUS
    thrust = 0.0064 * RHO * math.pi * RADIUS ** 2 * (OMEGA * RADIUS) ** 2
    base = thrust / BLADES * r ** 2 / np.sum(r ** 2 * RADIUS * (r[1] - r[0]))
    psi0 = 2.0 * math.pi * np.arange(BLADES) / BLADES
    rows = []
    for i in range(n_steps):
        psi = psi0 + OMEGA * h * i
        loads = np.outer(1.0 - 0.3 * np.sin(psi), base)
        rows.append(np.concatenate((loads.ravel(), psi, [-mu * OMEGA * RADIUS, 0.0, 0.02 * OMEGA * RADIUS])))
    return np.array(rows)


def steps_per_second(model_name: str, q: int, step_deg: float, seconds: float = 1.5) -> dict:
    model = InflowModel(blades=BLADES, stations=STATIONS, model=model_name, highest_harmonic=q,
                        rotor_radius=RADIUS, rotor_speed=OMEGA, air_density=RHO)
    h = math.radians(step_deg) / OMEGA
    n = int(round(5 * 360.0 / step_deg))
    u = _inputs(model, n, h)
    for i in range(min(n, 50)):  # warm-up
        model.set_inputs(u[i]); model.step(i * h, h); model.outputs()
    done, start, cpu_start = 0, time.perf_counter(), time.process_time()
    while True:
        for i in range(n):
            model.set_inputs(u[i])
            model.step(i * h, h)
            model.outputs()
        done += n
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            break
    cpu = time.process_time() - cpu_start
    return {"model": model_name, "highest_harmonic": q if model_name == "peters-he" else None,
            "states": model.states().size, "step_deg": step_deg,
            "substeps": model._solver.substeps(math.radians(step_deg)),
            "steps_per_second": round(done / elapsed, 1), "microseconds_per_step": round(1e6 * elapsed / done, 1),
            # CPU time of this process: less sensitive than wall time to other jobs on the machine.
            "steps_per_cpu_second": round(done / cpu, 1)}


def main() -> None:
    cases = [("peters-he", 4, 2.0), ("peters-he", 12, 2.0), ("peters-he", 4, 4.5), ("peters-he", 12, 4.5),
             ("pitt-peters", 0, 2.0), ("uniform", 0, 2.0)]
    results = [steps_per_second(*c) for c in cases]
    print(json.dumps({"benchmark": "inflow", "blades": BLADES, "stations": STATIONS,
                      "python": platform.python_version(), "cpu_count": os.cpu_count(),
                      "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
                      "results": results}, indent=1))


if __name__ == "__main__":
    main()
