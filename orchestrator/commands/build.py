"""``helicosim build``: write the FMUs (fuselage, rotor, inflow) for FMI tools."""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

NAME = "build"
HELP = "build the FMI 2.0 co-simulation FMUs"
DESCRIPTION = ("Build fuselage.fmu, rotor.fmu and inflow.fmu (pythonfmu). The number of blades and "
               "aerodynamic stations is fixed in the rotor and inflow FMUs at build time. With a C compiler "
               "($CC, cc, gcc or clang) the linux64 binary is a shim that loads the Python runtime itself, so "
               "the FMUs also load in FMI tools that are not Python processes; the interpreter running this "
               "build is recorded as that runtime (HELICOSIM_PYTHON or ~/.config/helicosim/python override it).")


def add_arguments(p) -> None:
    p.add_argument("--out", default="fmus_built", help="output folder (default: %(default)s)")
    p.add_argument("--blades", type=int, default=4, help="number of blades B (default: %(default)s)")
    p.add_argument("--stations", type=int, default=20, help="aerodynamic stations per blade K (default: %(default)s)")
    p.add_argument("--components", nargs="+", default=None, metavar="NAME",
                   help="components to build (default: every component this installation has)")
    shim = p.add_mutually_exclusive_group()
    shim.add_argument("--require-shim", dest="shim", action="store_const", const=True, default=None,
                      help="fail unless the linux64 shim can be built (default: the shim when a C compiler works)")
    shim.add_argument("--no-shim", dest="shim", action="store_const", const=False,
                      help="keep pythonfmu's linux64 binary (hosts that are not Python processes then need LD_PRELOAD)")


def available_components() -> list[str]:
    from orchestrator.fmu_build import COMPONENTS, SOURCE_ROOT

    return [c for c in COMPONENTS if (SOURCE_ROOT / c / "slave.py").is_file() and (SOURCE_ROOT / c / "model.py").is_file()]


def run(args) -> int:
    from orchestrator.fmu_build import COMPONENTS, build_fmu

    if not 1 <= args.blades <= 8:
        raise ValueError(f"--blades {args.blades}: must be an integer in 1..8")
    if not 1 <= args.stations <= 100:
        raise ValueError(f"--stations {args.stations}: must be an integer in 1..100")
    names = args.components or available_components()
    for n in names:
        if n not in COMPONENTS:
            raise ValueError(f"--components {n}: unknown; choose from {', '.join(COMPONENTS)}")
    from orchestrator.fmu_build import ShimWarning

    for n in names:
        sizes = {} if n == "fuselage" else {"blades": args.blades, "stations": args.stations}
        print(f"building {n}.fmu {sizes or ''}...", file=sys.stderr, flush=True)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ShimWarning)
            path = build_fmu(n, Path(args.out), sizes, shim=getattr(args, "shim", None))
        for w in caught:
            if issubclass(w.category, ShimWarning):
                print(f"warning: {w.message}", file=sys.stderr)
            else:
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        print(f"{path} ({path.stat().st_size / 1024:.0f} KiB)")
    return 0
