"""Per-step time of the Leishman-Beddoes model, numpy reference against the compiled kernel
(fmus/rotor/lb_kernel.py), for 4 blades x 12 and x 20 stations (SC1095 inboard and outboard, SC1094R8
mid-span, one vectorised object), one rotor revolution at 2-degree azimuth steps, Omega = 27 rad/s,
forward flight mu = 0.3 (UH-60A radius and chord), inputs precomputed. Also the rotor's whole
aerodynamic update without the blade kinematics (section flow, L-B step, airloads, as
RotorModel._aero_update calls them) on the same inputs.

Each time is the minimum over ``repeats`` runs of the revolution, wall clock (``*_us_per_step``) and
process CPU time (``*_cpu_us_per_step``, less disturbed when other work shares the machine; the minimum is
the least disturbed run). Prints one JSON object."""
from __future__ import annotations

import json
import math
import time

import numpy as np

from fmus.common.compiled import COMPILED, FALLBACK_REASON
from fmus.common.config import data_dir
from fmus.rotor.airfoil_tables import load_airfoil_table
from fmus.rotor.lb_parameters import load_parameters
from fmus.rotor.leishman_beddoes import LBAirfoil, LeishmanBeddoes
from fmus.rotor.section_flow import section_airloads, section_flow

OMEGA, RADIUS, CHORD, MU, SOUND = 27.0, 8.1778, 0.5273, 0.3, 340.3


def rotor_inputs(blades: int, stations: int, steps: int):
    r = np.linspace(0.16, 0.98, stations)[None, :]
    dpsi = math.radians(2.0)
    blade_psi = np.arange(blades)[:, None] * 2 * math.pi / blades
    out = []
    for n in range(steps + 1):
        psi = n * dpsi + blade_psi
        ut = OMEGA * RADIUS * (r + MU * np.sin(psi))
        up = OMEGA * RADIUS * (0.04 + 0.02 * r * np.cos(psi))
        theta = np.radians(12.0 - 8.0 * r - 7.0 * np.sin(psi))
        alpha = theta - np.arctan2(up, ut)
        speed = np.hypot(ut, up)
        q = np.radians(-7.0) * OMEGA * np.cos(psi) * CHORD / np.maximum(speed, 1.0)
        # the same section as a velocity in the rotating frame and a pitched triad, for the flow kernel
        v_abs = np.stack([np.zeros_like(ut), -ut, -up], axis=-1)
        c, s = np.cos(theta), np.sin(theta)
        triad = np.zeros(alpha.shape + (3, 3))
        triad[..., 0, 0] = 1.0
        triad[..., 1, 1], triad[..., 1, 2] = -c, s
        triad[..., 2, 1], triad[..., 2, 2] = -s, -c
        out.append((alpha, q, speed / SOUND, speed, v_abs, triad, np.radians(-7.0) * OMEGA * np.cos(psi)))
    return r, out


def case(blades: int, stations: int, repeats: int) -> dict:
    folder = data_dir() / "airfoils"
    airfoils = [LBAirfoil(load_parameters(folder / f"{s}.toml"), load_airfoil_table(folder / f"{s}.csv"))
                for s in ("sc1095", "sc1094r8")]
    steps = 180
    r, prepared = rotor_inputs(blades, stations, steps)
    index = np.where((r >= 0.49) & (r <= 0.82), 1, 0).repeat(blades, axis=0)
    dt = math.radians(2.0) / OMEGA
    chord = np.full(stations, CHORD)
    fraction = np.ones(stations)
    lambda_i = np.full((blades, stations), 6.0)
    result = {"blades": blades, "stations": stations, "steps": steps}
    for label, compiled in (("reference", False), ("kernel", True)):
        if compiled and not COMPILED:
            result[f"{label}_us_per_step"] = None
            continue
        model = LeishmanBeddoes(airfoils, (blades, stations), airfoil_index=index, compiled=compiled)
        a, q, m, v = prepared[0][:4]
        model.initialize(a, q, m, v, CHORD)
        model.step(a, q, m, v, CHORD, dt)  # compile (or load the cache) outside the timing
        saved = model.get_state()

        def lb_only():
            for a, q, m, v, *_ in prepared[1:]:
                model.step(a, q, m, v, CHORD, dt)

        def aero_update():  # the rotor's aerodynamic update: section flow, L-B step, airloads
            for *_, v_abs, triad, rate in prepared[1:]:
                flow = section_flow(v_abs, triad, lambda_i, rate, chord, SOUND, compiled=compiled)
                c = model.step(flow.alpha, flow.pitch_rate, flow.mach, flow.speed, chord[None, :], dt)
                section_airloads(flow, c.cl, c.cd, c.cm, chord, fraction, 1.225, compiled=compiled)

        for name, run in (("", lb_only), ("aero_update_", aero_update)):
            wall = cpu = math.inf
            for _ in range(repeats):
                model.set_state(saved)
                t0, c0 = time.perf_counter(), time.process_time()
                run()
                wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
            result[f"{label}_{name}us_per_step"] = round(wall / steps * 1e6, 2)
            result[f"{label}_{name}cpu_us_per_step"] = round(cpu / steps * 1e6, 2)
    if result["kernel_us_per_step"]:
        result["speed_up"] = round(result["reference_us_per_step"] / result["kernel_us_per_step"], 1)
        result["aero_update_speed_up"] = round(result["reference_aero_update_us_per_step"]
                                               / result["kernel_aero_update_us_per_step"], 1)
        result["kernel_ns_per_station_step"] = round(result["kernel_us_per_step"] * 1e3 / (blades * stations), 1)
        result["cpu_speed_up"] = round(result["reference_cpu_us_per_step"] / result["kernel_cpu_us_per_step"], 1)
    return result


def main(repeats: int = 7) -> dict:
    return {"benchmark": "leishman_beddoes", "azimuth_step_deg": 2.0, "omega_rad_s": OMEGA, "repeats": repeats,
            "timing": "minimum over the repeats of one revolution, per step (wall clock; cpu: process time)",
            "compiled_available": COMPILED, "fallback_reason": FALLBACK_REASON,
            "cases": [case(4, 12, repeats), case(4, 20, repeats)]}


if __name__ == "__main__":
    print(json.dumps(main()))
