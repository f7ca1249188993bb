"""What a whole-aircraft trim reports: the JSON summary (Li & Chen 2010 Table 2 conventions), the
comparison with the flight-test counter's published values, and the Markdown report.

Conventions (Li & Chen Table 2): degrees; blade pitch theta = theta0 + theta1c cos(psi) + theta1s
sin(psi) (the blade-pitch harmonics, after the swashplate phase; the swashplate inputs are reported
beside them); pitch attitude nose up and roll right positive (Euler 3-2-1). The reference values
are the UH-60A Airloads Program counters as Li & Chen quote them (flight test, UMARC, their
calculation), shipped in ``fmus/data/uh60a/flight_test_counters.json``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from fmus.common.config import data_dir

from .aircraft_trim import AircraftTrimResult
from .airload_features import advancing_side_negative_lift, moment_stall_cycles

DEG = 180.0 / math.pi
TABLE2_KEYS = (("theta0", "collective_theta0"), ("theta1c", "lateral_cyclic_theta1c"),
               ("theta1s", "longitudinal_cyclic_theta1s"), ("theta0_tail", "tail_rotor_collective_theta0t"),
               ("pitch", "fuselage_pitch_theta_b"), ("roll", "fuselage_roll_phi_b"))
TABLE2_LABELS = {"theta0": "collective theta0", "theta1c": "lateral cyclic theta1c",
                 "theta1s": "longitudinal cyclic theta1s", "theta0_tail": "tail-rotor collective theta0t",
                 "pitch": "fuselage pitch theta_b", "roll": "fuselage roll phi_b"}
TARGET_DEG = 1.5      # each Table 2 value within 1.5 deg of flight test (Li & Chen's worst: 1.68 deg)


def flight_test_reference(counter: str) -> dict[str, Any] | None:
    """The published values of a flight-test counter (``C8534``, ``C9017``), or None."""
    if not counter:
        return None
    data = json.loads((data_dir() / "uh60a" / "flight_test_counters.json").read_text())
    return data.get(counter)


def _mean(result: AircraftTrimResult, name: str) -> float:
    names = result.last_revolution.names
    return float(np.mean(result.last_revolution.data[1:, names.index(name)]))


def summary(result: AircraftTrimResult, system: str, names: dict[str, str]) -> dict[str, Any]:
    """The JSON document of ``helicosim trim --json``."""
    fus, rotor, inflow = names["fuselage"], names["rotor"], names["inflow"]
    run = result.last_revolution
    col = {n: j for j, n in enumerate(run.names)}
    rows = run.data[1:]
    f, m = result.residuals_physical
    omega = result.flight_condition.rotor_speed
    power = _mean(result, f"{rotor}.power")
    psi1 = np.degrees(np.mod(rows[:, col[f"{rotor}.psi[1]"]], 2 * math.pi))
    order = np.argsort(psi1)
    x = result.unknowns
    doc = {
        "system": system,
        "converged": bool(result.converged),
        "evaluations": int(sum(s["evaluations"] for s in result.stages)),
        "wall_s": float(result.wall_s),
        "revolutions": float(result.revolutions),
        "periodicity": float(result.trim.periodicity),
        "controls_deg": {"theta0": _mean(result, f"{rotor}.pitch.theta0") * DEG,
                         "theta1c": _mean(result, f"{rotor}.pitch.theta1c") * DEG,
                         "theta1s": _mean(result, f"{rotor}.pitch.theta1s") * DEG,
                         "theta0_tail": float(x[3]) * DEG},
        "swashplate_deg": {"theta1c": float(x[1]) * DEG, "theta1s": float(x[2]) * DEG},
        "attitude_deg": {"pitch": _mean(result, f"{fus}.theta") * DEG, "roll": _mean(result, f"{fus}.phi") * DEG},
        "residuals": {"F": f.tolist(), "M": m.tolist()},
        "flight_condition": result.flight_condition.as_dict(),
        "rotor": {"CT": _mean(result, f"{rotor}.CT"), "power_W": power,
                  "tail_power_W": _mean(result, f"{fus}.tail.power"), "torque_Nm": power / omega,
                  "stabilator_incidence_deg": _mean(result, f"{fus}.stabilator.incidence") * DEG,
                  "mean_inflow_lambda0": _mean(result, f"{inflow}.lambda0"),
                  "flapping_deg": {k: _mean(result, f"{rotor}.{k}") * DEG for k in ("beta0", "beta1c", "beta1s")}},
        "airloads": {"r_over_R": 0.865, "psi_deg": psi1[order].tolist(),
                     "M2Cn": rows[order, col[f"{rotor}.M2Cn"]].tolist(),
                     "M2Cm": rows[order, col[f"{rotor}.M2Cm"]].tolist(),
                     "M2Cc": rows[order, col[f"{rotor}.M2Cc"]].tolist()},
        "stages": result.stages,
    }
    air = doc["airloads"]
    doc["airload_features"] = {
        "advancing_side_negative_lift": advancing_side_negative_lift(air["psi_deg"], air["M2Cn"]),
        "retreating_side_moment_stall": moment_stall_cycles(air["psi_deg"], air["M2Cm"], air["M2Cn"])}
    return doc


def table2(doc: dict[str, Any], reference: dict[str, Any] | None) -> list[dict[str, Any]] | None:
    """Rows of the Table 2 comparison: ours beside flight test, UMARC and Li & Chen."""
    if not reference or "table2_deg" not in reference:
        return None
    ours = dict(doc["controls_deg"], **doc["attitude_deg"])
    rows = []
    for key, ref_key in TABLE2_KEYS:
        flight, umarc, li_chen = reference["table2_deg"][ref_key]
        rows.append({"quantity": key, "label": TABLE2_LABELS[key], "flight_test": flight, "UMARC": umarc,
                     "Li_Chen_2010": li_chen, "helicosim": ours[key], "helicosim_minus_flight_test": ours[key] - flight,
                     "within_target": abs(ours[key] - flight) <= TARGET_DEG})
    return rows


def markdown(doc: dict[str, Any], rows: list[dict[str, Any]] | None, counter: str, plot: str | None) -> str:
    fc = doc["flight_condition"]
    lines = [f"# helicosim trim: {doc['system']}", "",
             f"{'Converged' if doc['converged'] else 'NOT converged'} in {doc['evaluations']} evaluations "
             f"({doc['revolutions']:.0f} revolutions, {doc['wall_s']:.1f} s); periodicity {doc['periodicity']:.2e}; "
             f"residual force {np.linalg.norm(doc['residuals']['F']):.3g} N, moment "
             f"{np.linalg.norm(doc['residuals']['M']):.3g} N m.", "",
             "## Flight condition", "",
             f"mu = {fc['mu']:.4f}, C_W/sigma = {fc['CW_over_sigma']:.4f}, V = {fc['airspeed_m_s']:.3f} m/s, "
             f"rho = {fc['air_density_kg_m3']:.5f} kg/m^3, T = {fc['temperature_K']:.2f} K, "
             f"tip Mach {fc['tip_mach']:.4f}, W = {fc['gross_weight_N']:.0f} N, flight path "
             f"{fc['flight_path_angle_deg']:.2f} deg, turn rate {fc['turn_rate_deg_s']:.3f} deg/s.", "",
             "The gross weight, tip Mach number and temperature are assumptions of the system file "
             "(the counters' own values are not in the public data used); see its comments.", ""]
    if rows:
        lines += [f"## Li & Chen 2010 Table 2 ({counter}): controls and attitudes, deg", "",
                  "| quantity | flight test | UMARC | Li & Chen 2010 | helicosim | helicosim - flight test |",
                  "|---|---:|---:|---:|---:|---:|"]
        for r in rows:
            flag = "" if r["within_target"] else " (outside 1.5)"
            lines.append(f"| {r['label']} | {r['flight_test']:.2f} | {r['UMARC']:.2f} | {r['Li_Chen_2010']:.2f} | "
                         f"{r['helicosim']:.2f} | {r['helicosim_minus_flight_test']:+.2f}{flag} |")
        worst = max(rows, key=lambda r: abs(r["helicosim_minus_flight_test"]))
        lines += ["", f"Largest difference from flight test: {worst['label']}, "
                  f"{worst['helicosim_minus_flight_test']:+.2f} deg (target: each within {TARGET_DEG} deg; "
                  "Li & Chen's worst 1.68 deg, UMARC's 2.26 deg).", ""]
    rotor = doc["rotor"]
    lines += ["## Rotor", "",
              f"C_T = {rotor['CT']:.5f}, main-rotor power {rotor['power_W'] / 1e3:.1f} kW, torque "
              f"{rotor['torque_Nm'] / 1e3:.2f} kN m, tail-rotor power {rotor['tail_power_W'] / 1e3:.1f} kW, "
              f"stabilator {rotor['stabilator_incidence_deg']:.2f} deg; flapping beta0 "
              f"{rotor['flapping_deg']['beta0']:.2f}, beta1c {rotor['flapping_deg']['beta1c']:.2f}, beta1s "
              f"{rotor['flapping_deg']['beta1s']:.2f} deg; swashplate cyclic theta1c "
              f"{doc['swashplate_deg']['theta1c']:.2f}, theta1s {doc['swashplate_deg']['theta1s']:.2f} deg.", ""]
    neg = doc["airload_features"]["advancing_side_negative_lift"]
    stall = doc["airload_features"]["retreating_side_moment_stall"]
    lines += ["## Airloads at r/R = 0.865", "",
              f"- Minimum M^2 c_n {neg['min_M2Cn']:.4f} at psi = {neg['psi_of_min_deg']:.0f} deg "
              f"({'negative' if neg['negative'] else 'positive'}, "
              f"{'on' if neg['on_advancing_side'] else 'not on'} the advancing side 60-150 deg; the C8534 flight-test "
              "signature is negative lift there).",
              f"- Moment stalls on the retreating side (M^2 c_m drops of at least {stall['prominence_threshold']:.4f}): "
              + (", ".join(f"psi = {e['psi_deg']:.0f} deg (drop {e['drop_M2Cm']:.4f}, lift peak at "
                           f"{e['lift_peak_psi_deg']:.0f} deg{'' if e['lift_falls_after_peak'] else ', no lift overshoot'})"
                           for e in stall["events"]) or "none")
              + (" (two dynamic-stall cycles, as C9017's flight test shows)" if stall["two_cycles"] else ""), ""]
    if plot:
        lines += [f"![airloads and Table 2]({Path(plot).name})", ""]
    return "\n".join(lines)
