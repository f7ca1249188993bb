"""Benchmark of the elastic blade: UH-60A modes, fan plot, and the time-domain calls.

Run: ``python benchmarks/bench_modes.py``; prints one JSON object (seconds, best of N repeats).
"""
from __future__ import annotations

import json
import os
import tempfile
import time

import numpy as np

from fmus.common.config import data_dir
from fmus.rotor.blade import ElasticBlade, SectionAirloads
from fmus.rotor.blade_definition import load_blade_definition
from fmus.rotor.inertial_loads import HubKinematics
from fmus.rotor.modes import draw_fan_plot, fan_plot_sweep, rotating_modes


def best(fn, repeats):
    times = []
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    path = data_dir() / "uh60a" / "uh60a_blade.toml"
    t_load, d = best(lambda: load_blade_definition(path), 3)
    t_build, blade = best(lambda: ElasticBlade(d, 27.0), 3)
    t_modes, res = best(lambda: rotating_modes(ElasticBlade(d, 27.0), 12), 3)
    speeds = np.linspace(0.0, 1.1 * 27.0, 12)
    t_fan, fan = best(lambda: fan_plot_sweep(d, speeds, 10), 1)
    with tempfile.TemporaryDirectory() as tmp:
        t_draw, _ = best(lambda: draw_fan_plot(fan, os.path.join(tmp, "fan.png"), 27.0), 1)

    # time-domain calls, 4 blades, 30 aerodynamic stations, hub motion, gravity, follower airloads
    B, K = 4, 30
    rotor = ElasticBlade(d, 27.0, n_blades=B)
    rng = np.random.default_rng(0)
    q = np.broadcast_to(res.steady_q, (B, rotor.n_dof)) + 1e-3 * rng.standard_normal((B, rotor.n_dof))
    qd = 1e-2 * rng.standard_normal((B, rotor.n_dof))
    hub = HubKinematics(velocity=np.array([-60.0, 0.0, -3.0]), angular_velocity=np.array([0.01, 0.02, 0.0]),
                        gravity=np.array([0.0, 0.0, -9.81]), azimuth=np.arange(B) * np.pi / 2)
    r = np.linspace(1.2, 8.1, K)
    air = SectionAirloads(r=r, force=rng.standard_normal((B, K, 3)) * 100.0)
    kw = dict(hub=hub, control_pitch=0.15, airloads=air)
    t_f, f = best(lambda: rotor.generalized_force(q, qd, **kw), 10)
    t_m, Mm = best(lambda: rotor.mass_matrix(q, 0.15), 10)
    t_kc, _ = best(lambda: rotor.tangent_matrices(q, qd, **kw), 3)
    t_sk, _ = best(lambda: rotor.section_kinematics(q, qd, r, 0.15, hub), 10)
    qdd = np.linalg.solve(Mm, f[..., None])[..., 0]
    t_root, _ = best(lambda: rotor.root_loads(q, qd, qdd, **kw), 10)
    print(json.dumps({
        "blade": "UH-60A (fmus/data/uh60a/uh60a_blade.toml)",
        "elements": d.elements, "n_dof": blade.n_dof, "gauss_points": d.gauss_points,
        "load_definition_s": t_load, "build_blade_s": t_build,
        "modes_s": t_modes, "modes_newton_iterations": res.newton_iterations,
        "fan_plot_sweep_s": t_fan, "fan_plot_speeds": int(speeds.size), "fan_plot_draw_s": t_draw,
        "time_domain_blades": B, "time_domain_stations": K,
        "generalized_force_s": t_f, "mass_matrix_s": t_m, "tangent_K_and_C_s": t_kc,
        "section_kinematics_s": t_sk, "root_loads_s": t_root,
        "cpu_count": os.cpu_count(), "load_average_1min": os.getloadavg()[0],
    }))


if __name__ == "__main__":
    main()
