"""``helicosim modes BLADE.toml``: rotating natural frequencies of an elastic blade (Li & Chen 2010, Table 1).

Nonlinear steady deflection under the centrifugal load, then the eigenproblem linearised about it
(``fmus/rotor/modes.py``). Prints a table, or with ``--json`` one object
``{"omega": ..., "modes": [{"order_overall", "type", "order", "frequency_hz", "per_rev"}, ...]}``.
``--fan-plot PNG`` sweeps the rotor speed from 0 to 110 % with mode tracking and draws the fan plot
with the 1/rev..8/rev lines; ``--compare-table1`` prints Li & Chen (2010) Table 1 (UMARC and their
calculation) beside the result with the error in percent.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

NAME = "modes"
HELP = "rotating natural frequencies of a blade definition (table, JSON, fan plot, Table 1 comparison)"


def _rotor_speed(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--omega {text!r} is not a number") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"--omega {text!r}: must be a finite number > 0 rad/s")
    return v


def _count(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 1 <= v <= 60:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer in 1..60")
    return v


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("blade", help="blade definition TOML ([blade] table + sectional-property CSV)")
    parser.add_argument("--omega", type=_rotor_speed, default=None,
                        help="rotor speed, rad/s (default: rotor_speed of the definition)")
    parser.add_argument("--modes", type=_count, default=12, help="number of modes (default 12)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    parser.add_argument("--fan-plot", metavar="PNG", default=None,
                        help="sweep 0..110 %% of the rotor speed and write the fan plot to PNG")
    parser.add_argument("--fan-points", type=_count, default=12,
                        help="rotor speeds in the sweep, 0..110 %% (default 12, i.e. every 10 %%)")
    parser.add_argument("--compare-table1", action="store_true",
                        help="print Li & Chen (2010) Table 1 (UH-60A, UMARC and Li & Chen) beside the result")


def _table1():
    from fmus.common.config import data_dir

    doc = json.loads((data_dir() / "uh60a" / "flight_test_counters.json").read_text())
    return {k: v for k, v in doc["table1_rotating_frequencies_per_rev"].items() if not k.startswith("_")}


def run(args) -> int:
    from fmus.rotor.blade import ElasticBlade
    from fmus.rotor.blade_definition import load_blade_definition
    from fmus.rotor.modes import draw_fan_plot, fan_plot_sweep, rotating_modes

    definition = load_blade_definition(args.blade)
    omega = args.omega if args.omega is not None else definition.rotor_speed
    if omega is None:
        raise ValueError(f"no rotor speed: give --omega RAD_S or rotor_speed in {args.blade!r} [blade]")
    if args.fan_plot is not None:
        from orchestrator.results import check_writable

        out = Path(args.fan_plot)
        if out.suffix.lower() != ".png":
            raise ValueError(f"--fan-plot {args.fan_plot!r}: must be a .png file name")
        check_writable(out, "--fan-plot")
    res = rotating_modes(ElasticBlade(definition, omega), args.modes)
    table1 = _table1() if args.compare_table1 else None
    lab = res.by_label()

    if args.json:
        obj = {"omega": omega, "modes": [{k: v for k, v in m.as_dict().items() if k != "energy_fractions"}
                                         for m in res.modes]}
        if table1 is not None:
            obj["table1"] = [{"mode": key, "umarc_per_rev": u, "li_chen_per_rev": lc,
                              "per_rev": lab[key].per_rev if key in lab else None,
                              "error_percent_vs_umarc": (100 * (lab[key].per_rev / u - 1)) if key in lab else None}
                             for key, (u, lc) in table1.items()]
        print(json.dumps(obj))
    else:
        print(f"{definition.source}: rotor speed {omega:g} rad/s, {definition.elements} elements, "
              f"steady deflection in {res.newton_iterations} Newton iterations")
        print(f"{'#':>3} {'type':8s} {'order':>5} {'Hz':>10} {'per rev':>9}  energy (axial/lag/flap/torsion)")
        for m in res.modes:
            ef = "/".join(f"{m.energy_fractions[t]:.2f}" for t in ("axial", "lag", "flap", "torsion"))
            print(f"{m.order_overall:3d} {m.type:8s} {m.order:5d} {m.frequency_hz:10.4f} {m.per_rev:9.4f}  {ef}")
        if table1 is not None:
            print("\nLi & Chen (2010) Table 1, UH-60A at 27.0 rad/s (per rev)")
            print(f"{'mode':10s} {'UMARC':>8} {'Li&Chen':>8} {'ours':>8} {'error %':>8}")
            for key, (u, lc) in table1.items():
                ours = lab[key].per_rev if key in lab else float("nan")
                print(f"{key:10s} {u:8.3f} {lc:8.3f} {ours:8.3f} {100 * (ours / u - 1):+8.2f}")
    if args.fan_plot is not None:
        speeds = np.linspace(0.0, 1.1 * omega, args.fan_points)
        fan = fan_plot_sweep(definition, speeds, n_modes=min(args.modes, 10))
        from orchestrator.results import write_atomic_via

        write_atomic_via(out, lambda tmp: draw_fan_plot(fan, tmp, omega))
        if not args.json:
            print(f"fan plot: {out}")
    return 0
