"""``helicosim ssp``: write a system description as an SSP 1.0 package for other FMI tools."""
from __future__ import annotations

import sys

NAME = "ssp"
HELP = "export a system as an SSP package (SystemStructure.ssd + the FMUs)"
DESCRIPTION = ("Write the system (a TOML file or a built-in name) as an SSP 1.0 package: "
               "SystemStructure.ssd with the components, every scalar connection, the parameter values "
               "and constant inputs, and the FMUs under resources/. The communication step, algorithm "
               "and order, which SSP 1.0 cannot express, are in the annotation org.helicosim.master.")


def add_arguments(p) -> None:
    from orchestrator.commands.run import builtin_names

    p.add_argument("system", nargs="?", default=None,
                   help=f"system description TOML, or the name of a built-in one ({', '.join(builtin_names())})")
    p.add_argument("--out", default=None, help="the .ssp file (default: <system name>.ssp)")
    p.add_argument("--fmu-dir", default="helicosim_fmus", help="where FMUs are built on demand (default: %(default)s)")
    p.add_argument("--step-deg", type=float, default=None, help="override the communication step (deg, < 5)")
    p.add_argument("--quiet", action="store_true", help="no progress output")


def run(args) -> int:
    from orchestrator.commands.run import load_with_step
    from orchestrator.ssp import write_ssp

    from orchestrator.results import check_writable

    path, spec = load_with_step(args.system, args.step_deg)
    check_writable(args.out or f"{path.stem}.ssp", "--out")
    say = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    out = write_ssp(spec, args.out or f"{path.stem}.ssp", args.fmu_dir, progress=say)
    print(f"wrote {out} ({out.stat().st_size / 1024:.0f} KiB)")
    return 0
