"""The ``helicosim`` command line. Sub-commands live in ``orchestrator/commands/``, one module
each; a failure prints one line ``helicosim <command>: error: <reason>`` and exits non-zero."""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from . import commands


def _command_modules():
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            yield importlib.import_module(f"{commands.__name__}.{info.name}")


def version() -> str:
    """The installed distribution's version; from pyproject.toml when run from a source tree."""
    from importlib import metadata
    from pathlib import Path

    try:
        return metadata.version("helicosim")
    except metadata.PackageNotFoundError:
        import tomllib

        pyproject = Path(__file__).resolve().parent.parent / "pyproject.toml"
        try:
            return tomllib.loads(pyproject.read_text())["project"]["version"] + " (source tree)"
        except (OSError, KeyError, tomllib.TOMLDecodeError):
            return "unknown (not installed)"


def build_parser() -> tuple[argparse.ArgumentParser, dict]:
    parser = argparse.ArgumentParser(
        prog="helicosim",
        description="Helicopter comprehensive analysis (Li & Chen 2010) as FMI 2.0 co-simulation FMUs.")
    parser.add_argument("--version", action="version", version=f"helicosim {version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    runners = {}
    for mod in _command_modules():
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=getattr(mod, "DESCRIPTION", mod.HELP))
        mod.add_arguments(p)
        runners[mod.NAME] = mod.run
    return parser, runners


def main(argv: list[str] | None = None) -> int:
    parser, runners = build_parser()
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help()
        return 2
    from .interrupts import Terminated, install

    restore_signals = install(sigterm=True)
    try:
        return int(runners[args.command](args) or 0)
    except BrokenPipeError:  # output piped into a program that stopped reading (e.g. head)
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"helicosim {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print(f"helicosim {args.command}: terminated", file=sys.stderr)
        return 143
    except Exception as exc:  # one line for the user; the traceback with HELICOSIM_DEBUG=1
        import os

        if os.environ.get("HELICOSIM_DEBUG"):
            raise
        print(f"helicosim {args.command}: error: {exc}", file=sys.stderr)
        return 1
    finally:
        restore_signals()


if __name__ == "__main__":
    sys.exit(main())
