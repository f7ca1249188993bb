"""NASA Langley LDV inflow comparison: prints one JSON object and writes a PNG.

Runs the trimmed rigid-blade rotor + Peters-He inflow of ``tests/test_rotor_ldv.py`` (same code,
imported) for mu = 0.15 and 0.23 and reports, per case: the trimmed controls (and the measured
ones in the source's convention), CT, the revolution-averaged model outputs lambda0, lambda1c,
lambda1s, momentum theory, the least-squares fits ``l0 + l1c r cos psi + l1s r sin psi`` of the
measured map and of the computed field at the same points, the point-wise differences along the
longitudinal (psi = 0/180 deg) and lateral (90/270 deg) diameters, and the wall time. It also
evaluates the exact linearised actuator-disk theory (``tests/reference_actuator_disk.py``) for the
rotor's revolution-mean loading, on the disk and in a plane ``--plane-height`` above it (default one
chord, 0.077 R: a candidate height of the measurement plane, which the copied data do not give), and
reports the same fits. The PNG shows measured (points, +-1 std bars), Peters-He (line) and the exact
theory on and above the disk (dashed, dotted) along both diameters.

    python benchmarks/ldv_comparison.py [--png ldv_comparison.png] [--step-deg 4.8] [--stations 12]
                                        [--harmonic 4] [--unsteady] [--revolutions 3] [--plane-height 0.0767]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.reference_actuator_disk import (disk_quadrature, induced_inflow_above_disk,  # noqa: E402
                                           induced_inflow_on_disk, pressure_jump_from_station_loads)
from tests.test_rotor_ldv import CASES, STATIONS, STEP_DEG, HARMONIC, field_at, linear_fit, simulate  # noqa: E402

DIAMETERS = {"longitudinal": (0.0, 180.0), "lateral": (90.0, 270.0)}


def diameter_points(res: dict, name: str) -> list[dict]:
    """Measured and computed inflow at the measured points of one diameter (coordinate s/R along it)."""
    meas = res["measured"]
    pos, neg = DIAMETERS[name]
    out = []
    for sign, psi_deg in ((1.0, pos), (-1.0, neg)):
        sel = np.isclose(np.degrees(meas["psi"]), psi_deg)
        for r, lam, std, comp in zip(meas["r"][sel], meas["lam"][sel], meas["std"][sel],
                                     res["computed_at_points"][sel]):
            out.append({"psi_deg": psi_deg, "r": float(r), "s": float(sign * r), "measured": float(lam),
                        "std": float(std), "computed": float(comp)})
    return sorted(out, key=lambda p: p["s"])


def exact_theory(res: dict, plane_height: float) -> dict:
    """Exact actuator-disk field of the rotor's loading: fits at the measurement points on the disk and at
    ``plane_height`` (over R) above it, and the field along both diameters for the plot."""
    dp = pressure_jump_from_station_loads(res["loads_bar"], res["azimuths"], res["station_rbar"], blades=4)
    quad = disk_quadrature(dp, 240, 1440)
    meas = res["measured"]
    on_disk = induced_inflow_on_disk(meas["r"], meas["psi"], res["mean_flow"], quad)
    pts = np.column_stack((meas["r"] * np.cos(meas["psi"]), meas["r"] * np.sin(meas["psi"]),
                           np.full(meas["r"].size, plane_height)))
    above = induced_inflow_above_disk(pts, res["mean_flow"], quad)
    s = np.linspace(-0.99, 0.99, 67)
    lines = {}
    for name, (pos, neg) in DIAMETERS.items():
        psi = np.where(s >= 0, math.radians(pos), math.radians(neg))
        r = np.abs(s)
        lines[name] = (s, induced_inflow_on_disk(r, psi, res["mean_flow"], quad),
                       induced_inflow_above_disk(np.column_stack((r * np.cos(psi), r * np.sin(psi),
                                                                  np.full(r.size, plane_height))), res["mean_flow"], quad))
    rms = lambda d: float(np.sqrt(np.mean(d ** 2)))  # noqa: E731
    return {"plane_height_over_R": plane_height,
            "fit_on_disk": linear_fit(meas["psi"], meas["r"], on_disk),
            "fit_at_plane": linear_fit(meas["psi"], meas["r"], above),
            "rms_vs_measured": {"peters_he_on_disk": rms(res["computed_at_points"] - meas["lam"]),
                                "exact_on_disk": rms(on_disk - meas["lam"]), "exact_at_plane": rms(above - meas["lam"])},
            "_lines": lines}


def summary(mu: float, res: dict, wall: float) -> dict:
    case = CASES[mu]
    keep = ("mu", "lambda_free", "momentum_lambda_i", "trim_converged", "trim_iterations", "trim_evaluations",
            "periodicity", "controls_deg", "ct_mean", "lambda0_output", "lambda1c_output", "lambda1s_output",
            "fit_measured", "fit_computed")
    out = {k: res[k] for k in keep}
    t0, t1c, t1s = case.controls_deg
    out["controls_measured_deg_ours"] = {"theta0": t0, "theta1c": -t1c, "theta1s": -t1s}
    fm, fc = res["fit_measured"], res["fit_computed"]
    out["difference"] = {k: fc[k] - fm[k] for k in ("l0", "l1c", "l1s")}
    out["relative_difference"] = {k: (fc[k] - fm[k]) / fm[k] for k in ("l0", "l1c")}
    out["measured_l0_vs_momentum"] = fm["l0"] / res["momentum_lambda_i"] - 1.0
    for name in DIAMETERS:
        pts = diameter_points(res, name)
        out[f"{name}_points"] = pts
        outer = [p for p in pts if p["r"] >= 0.5]
        if outer:
            d = np.array([p["computed"] - p["measured"] for p in outer])
            s = np.array([p["std"] for p in outer])
            out[f"{name}_outer_within_1std"] = int(np.sum(np.abs(d) <= s))
            out[f"{name}_outer_within_2std"] = int(np.sum(np.abs(d) <= 2 * s))
            out[f"{name}_outer_points"] = len(outer)
            out[f"{name}_outer_rms_difference"] = float(np.sqrt(np.mean(d ** 2)))
    if "exact" in res:
        out["exact_actuator_disk"] = {k: v for k, v in res["exact"].items() if not k.startswith("_")}
    out["wall_time_s"] = wall
    return out


def plot(results: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(results), 2, figsize=(11, 4.2 * len(results)), squeeze=False)
    s = np.linspace(-1.0, 1.0, 201)
    for row, (mu, res) in enumerate(results.items()):
        for col, name in enumerate(DIAMETERS):
            ax = axes[row, col]
            pos, neg = DIAMETERS[name]
            psi = np.where(s >= 0, math.radians(pos), math.radians(neg))
            comp = field_at(res["inflow"], res["mean_states"], psi, np.abs(s))
            ax.plot(s, comp, "-", label="computed (Peters-He Q=4, trimmed rotor, rev. mean)")
            if "exact" in res:
                se, on_disk, above = res["exact"]["_lines"][name]
                h = res["exact"]["plane_height_over_R"]
                ax.plot(se, on_disk, "--", color="C3", lw=1, label="exact actuator disk, same loading, on the disk")
                ax.plot(se, above, ":", color="C3", lw=1.5, label=f"exact actuator disk, {h:.3g} R above")
            pts = diameter_points(res, name)
            ax.errorbar([p["s"] for p in pts], [p["measured"] for p in pts], yerr=[p["std"] for p in pts],
                        fmt="o", ms=4, capsize=2, label="measured (LDV, +-1 std)")
            fm, fc = res["fit_measured"], res["fit_computed"]
            trig = math.cos if name == "longitudinal" else math.sin
            ref = math.radians(pos)
            ax.plot(s, fm["l0"] + (fm["l1c"] if name == "longitudinal" else fm["l1s"]) * s * trig(ref), ":",
                    label="linear fit, measured")
            ax.plot(s, fc["l0"] + (fc["l1c"] if name == "longitudinal" else fc["l1s"]) * s * trig(ref), "--",
                    label="linear fit, computed")
            ax.axhline(0.0, color="0.7", lw=0.8)
            left, right = ("front, psi 180", "aft, psi 0") if col == 0 else ("retreating, psi 270", "advancing, psi 90")
            ax.set_xlabel(f"r/R: {left} deg < 0 < {right} deg")
            ax.set_ylabel("induced inflow / tip speed (positive down)")
            ax.set_title(f"mu = {mu}: {name} diameter")
            ax.grid(alpha=0.3)
            if row == 0 and col == 0:
                ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--png", default="ldv_comparison.png")
    p.add_argument("--step-deg", type=float, default=STEP_DEG)
    p.add_argument("--stations", type=int, default=STATIONS)
    p.add_argument("--harmonic", type=int, default=HARMONIC)
    p.add_argument("--revolutions", type=int, default=3)
    p.add_argument("--unsteady", action="store_true", help="unsteady (L-B) instead of quasi-steady airloads")
    p.add_argument("--cases", default="0.15,0.23")
    p.add_argument("--plane-height", type=float, default=0.066 / 0.86,
                   help="height over R of the plane for the exact theory (default one chord)")
    args = p.parse_args(argv)
    results, out = {}, {"settings": {"step_deg": args.step_deg, "stations": args.stations, "harmonic": args.harmonic,
                                     "revolutions_per_trim_evaluation": args.revolutions,
                                     "aerodynamics": "unsteady" if args.unsteady else "quasi-steady"}}
    for mu in (float(x) for x in args.cases.split(",")):
        start = time.perf_counter()
        res = simulate(CASES[mu], step_deg=args.step_deg, stations=args.stations, harmonic=args.harmonic,
                       aerodynamics="unsteady" if args.unsteady else "quasi-steady", revolutions=args.revolutions)
        res["exact"] = exact_theory(res, args.plane_height)
        results[mu] = res
        out[f"mu_{mu}"] = summary(mu, res, time.perf_counter() - start)
    if args.png:
        plot(results, args.png)
        out["png"] = args.png
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
