"""``helicosim trim``: propulsive trim of the whole helicopter (fuselage prescribed, elastic rotor,
inflow) at the flight condition of a system; writes the Li & Chen Table 2 comparison (JSON,
Markdown), the trimmed revolution (CSV) and the airloads plot (PNG)."""
from __future__ import annotations

import math
import sys
from pathlib import Path

NAME = "trim"
HELP = "trim the whole helicopter at a flight condition and compare with flight test"
DESCRIPTION = ("Propulsive trim (Li & Chen 2010, section 3.1): find the main-rotor collective and cyclic, the "
               "tail-rotor collective and the fuselage pitch and roll that make the revolution-mean force and "
               "moment on the airframe vanish with the rotor and inflow periodic. Cold start (the first guess "
               "comes from momentum theory and a reduced-model trim). Writes JSON (Table 2 conventions), a "
               "Markdown report with the flight-test comparison, the trimmed revolution as CSV and a PNG of the "
               "airloads at r/R = 0.865.")


def add_arguments(p) -> None:
    p.add_argument("system", nargs="?", default="uh60a_c8534",
                   help="system TOML or built-in name (default: %(default)s; also uh60a_c9017)")
    p.add_argument("--json", default=None, help="JSON summary (default: <system>_trim.json)")
    p.add_argument("--out", default=None, help="CSV of the trimmed revolution (default: <system>_trim.csv)")
    p.add_argument("--plot", default=None, help="PNG of the airloads and the Table 2 comparison "
                   "(default: <system>_trim.png)")
    p.add_argument("--report", default=None, help="Markdown report (default: <system>_trim.md)")
    p.add_argument("--fmu-dir", default="helicosim_fmus", help="where FMUs are built on demand")
    p.add_argument("--backend", choices=("fmu", "in-process"), default=None, help="override every back end")
    p.add_argument("--step-deg", type=float, default=None, help="communication step (deg, < 5)")
    p.add_argument("--tolerance", type=float, default=None,
                   help="trim tolerance relative to 1%% of the weight (force, N) and the same in N m; "
                   "default: the system's trim_tolerance (1e-2, i.e. 1e-4 W, unless the system says otherwise)")
    p.add_argument("--max-iterations", type=int, default=20,
                   help="Newton-Broyden iterations (a Jacobian rebuild counts as one); default %(default)s")
    p.add_argument("--quiet", action="store_true")


def output_paths(args, system_name: str) -> dict[str, Path]:
    from orchestrator.results import check_writable

    stem = Path(system_name).stem
    paths = {"json": args.json or f"{stem}_trim.json", "csv": args.out or f"{stem}_trim.csv",
             "png": args.plot or f"{stem}_trim.png", "md": args.report or f"{stem}_trim.md"}
    return {k: check_writable(v, f"--{'out' if k == 'csv' else 'report' if k == 'md' else 'plot' if k == 'png' else k}")
            for k, v in paths.items()}


def write_outputs(result, names, spec, system_name: str, paths: dict[str, Path], say) -> dict:
    from orchestrator import trim_report
    from orchestrator.plots import plot_aircraft_trim
    from orchestrator.results import write_csv_atomic, write_json_atomic, write_text_atomic

    doc = trim_report.summary(result, system_name, names)
    counter = spec.settings.get("flight_test", "")
    rows = trim_report.table2(doc, trim_report.flight_test_reference(counter))
    if rows:
        doc["table2"] = rows
    last = result.last_revolution
    comments = [f"helicosim trim {system_name}: {'converged' if result.converged else 'NOT converged'}",
                "controls (deg): " + ", ".join(f"{k}={v:.4f}" for k, v in doc["controls_deg"].items()),
                "attitude (deg): " + ", ".join(f"{k}={v:.4f}" for k, v in doc["attitude_deg"].items())]
    write_csv_atomic(paths["csv"], last.names, last.units, last.data, comments)
    title = f"{spec.settings['description']}"
    plot_aircraft_trim(doc, rows, paths["png"], title=title)
    write_json_atomic(paths["json"], doc)
    write_text_atomic(paths["md"], trim_report.markdown(doc, rows, counter, str(paths["png"])))
    for k in ("json", "csv", "png", "md"):
        say(f"wrote {paths[k]}")
    return doc


def run(args) -> int:
    from orchestrator.aircraft_trim import trim_aircraft
    from orchestrator.commands.run import load_with_step

    path, spec = load_with_step(args.system, args.step_deg)
    say = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    paths = output_paths(args, path.name)
    say(f"trim {path}: {spec.settings['description']}")
    tolerance = spec.settings["trim_tolerance"] if args.tolerance is None else args.tolerance
    result, _, names = trim_aircraft(spec, fmu_dir=args.fmu_dir, backend=args.backend, tolerance=tolerance,
                                     max_iterations=args.max_iterations, say=say)
    doc = write_outputs(result, names, spec, path.stem, paths, lambda m: print(m))
    c, a = doc["controls_deg"], doc["attitude_deg"]
    print(f"trim {'converged' if result.converged else 'NOT converged'} ({doc['evaluations']} evaluations, "
          f"{doc['wall_s']:.1f} s): theta0 {c['theta0']:.2f}, theta1c {c['theta1c']:.2f}, theta1s {c['theta1s']:.2f}, "
          f"tail {c['theta0_tail']:.2f}, pitch {a['pitch']:.2f}, roll {a['roll']:.2f} deg; power "
          f"{doc['rotor']['power_W'] / 1e3:.0f} kW")
    if not result.converged:
        print("the trim did not converge: the residuals and the periodicity are in the JSON; see the progress "
              "lines above for the largest residual", file=sys.stderr)
        return 3
    return 0
