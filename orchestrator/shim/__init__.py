"""A C shim that lets the linux64 binary of a pythonfmu FMU load in any FMI host.

The problem: the pythonfmu 0.7 wrapper binary links no libpython (it leaves the Python C API
undefined, for the stable ABI), so it loads only into a process that already has Python's symbols
global: fmpy or libcosimpy work, a C/C++ host (OMSimulator, an FMU checker, a C master) fails at
dlopen with "undefined symbol: _Py_NoneStruct" unless started with LD_PRELOAD=libpython3.X.so,
and then the embedded interpreter takes its sys.path from whatever python3 is first on PATH.

The design (``fmi2_python_shim.c``): at ``helicosim build`` the system C compiler builds a small
shim, which becomes ``binaries/linux64/<id>.so``; pythonfmu's binary moves next to it as
``libpythonfmu-export.so``, with ``python-runtime.txt`` (the building interpreter, its libpython
and site folders: ``runtime_record``) and ``python-probe.py`` (``probe.py``). At the first
fmi2Instantiate the shim uses the Python already in the process if there is one; else it takes
HELICOSIM_PYTHON, else the interpreter named in ``~/.config/helicosim/python``, else the recorded
one, else the python3 on PATH, loads that interpreter's libpython with RTLD_GLOBAL, starts it with
the interpreter as program name (a venv's ``pyvenv.cfg`` then gives sys.prefix and its
site-packages) and without signal handlers, adds its site folders, releases the GIL, loads the
pythonfmu binary and forwards every fmi2 function. When none fits, fmi2Instantiate returns NULL
after one logger message naming each candidate and why it failed. The shim also empties
pythonfmu's static interpreter guard from an exit handler: left alone, pythonfmu 0.7 releases it
twice at process exit and corrupts the heap (a C host aborted with "free(): corrupted unsorted
chunks" after every FMI call had succeeded). An explicit choice (the
variable or the file) comes before the recorded interpreter: an override that a working recorded
interpreter silently beat could not do its job (a venv that lacks a package, another machine).

Alternatives weighed:

- *Document LD_PRELOAD* (before this): cannot be done by a user of a GUI tool started from a
  desktop or of a tool that sanitises its environment, and leaves sys.path to chance (PATH).
- *Patch the pythonfmu binary* (patchelf: DT_NEEDED libpython3.X.so.1.0 and an RPATH): one exact
  libpython path and version baked in, no fallback, no message through the FMI logger when it is
  missing (the host only sees a dlopen error), and a venv's site-packages still not found.
- *Rebuild pythonfmu's C++ wrapper linked to libpython*: needs CMake, a C++ compiler and the
  Python headers at build time, ties the FMU to one Python version, same sys.path problem.
- *A prebuilt shim binary in the package*: no compiler needed, but a binary in the source tree
  cannot be reviewed; the shim has no Python dependency, so compiling its ~550 lines with the
  system ``cc`` takes under a second (0.65 s measured), and CI and developer machines have one.
- *Start Python in a separate process and talk to it* (a proxy FMU): works with any Python, but
  every fmi2 call crosses a process boundary (tens of microseconds) and the FMU then needs its
  own server protocol; far more code than the problem needs.

Without a C compiler the build keeps pythonfmu's binary and says what a host then needs
(``NO_SHIM_HOST_NEEDS``). Windows: the win64 DLL is pythonfmu's, unchanged (a host needs the
Python folder with ``python3.dll`` on its DLL search path, i.e. on PATH); it cannot be built or
tested here. macOS: pythonfmu ships no binary.
"""
from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SHIM_SOURCE = Path(__file__).with_name("fmi2_python_shim.c")
PROBE_SOURCE = Path(__file__).with_name("probe.py")
WRAPPER_NAME = "libpythonfmu-export.so"     # pythonfmu's binary, next to the shim
RECORD_NAME = "python-runtime.txt"
PROBE_NAME = "python-probe.py"
NO_SHIM_HOST_NEEDS = ("a host that is not a Python process must be started with "
                      "LD_PRELOAD=<the libpython3.X.so of a Python with numpy and scipy> and that Python's "
                      "bin folder (an activated venv) first on PATH")

_compiled: dict[tuple[str, str], bytes] = {}   # (source digest, compiler command) -> shared library


class ShimError(RuntimeError):
    """The shim could not be compiled or the interpreter described; the message says why."""


def find_c_compiler() -> list[str] | None:
    """The compiler command: ``$CC`` if set (split like a shell word list, e.g. "gcc -m64"; an empty
    or unknown one means none), else cc, gcc or clang on PATH."""
    if "CC" in os.environ:
        words = shlex.split(os.environ["CC"])
        found = shutil.which(words[0]) if words else None
        return [found, *words[1:]] if found else None
    for name in ("cc", "gcc", "clang"):
        found = shutil.which(name)
        if found:
            return [found]
    return None


def fmi2_headers() -> Path:
    """The folder with the FMI 2.0 headers (fmpy ships the Modelica Association's)."""
    import fmpy

    folder = Path(fmpy.__file__).parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise ShimError(f"fmpy at {folder.parent} ships no FMI 2.0 headers (c-code/fmi2Functions.h)")
    return folder


def compile_shim(compiler: list[str]) -> bytes:
    """The shim's shared library, compiled with the command ``compiler`` (cached per source and
    compiler)."""
    digest = hashlib.sha256(SHIM_SOURCE.read_bytes()).hexdigest()
    key = (digest, " ".join(compiler))
    if key not in _compiled:
        with tempfile.TemporaryDirectory(prefix="helicosim_shim_") as tmp:
            out = Path(tmp) / "shim.so"
            cmd = [*compiler, "-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Wextra", "-fvisibility=hidden",
                   f"-I{fmi2_headers()}", "-o", str(out), str(SHIM_SOURCE), "-ldl", "-lpthread"]
            try:
                done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
            except (OSError, subprocess.TimeoutExpired) as exc:
                raise ShimError(f"the C compiler {' '.join(compiler)} could not be run: {exc}") from exc
            if done.returncode != 0 or not out.is_file():
                raise ShimError(f"the C compiler {' '.join(compiler)} failed on {SHIM_SOURCE.name}:\n"
                                f"{done.stderr.strip()}")
            _compiled[key] = out.read_bytes()
    return _compiled[key]


def runtime_record(python: str, min_version: str, requires: list[str]) -> str:
    """``python-runtime.txt``: what ``probe.py`` says about ``python``, plus the requirements the
    shim checks other interpreters against. Raises ShimError if ``python`` cannot run the FMU."""
    try:
        done = subprocess.run([python, str(PROBE_SOURCE), min_version, *requires], capture_output=True,
                              text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise ShimError(f"the interpreter {python} could not be asked about itself: {exc}") from exc
    if done.returncode != 0:
        raise ShimError(f"the interpreter {python} could not run {PROBE_SOURCE.name}: {done.stderr.strip()}")
    lines = done.stdout.splitlines()
    unfit = [ln.split("=", 1)[1] for ln in lines if ln.startswith("unfit=")]
    if unfit:
        raise ShimError(f"the interpreter {python} cannot run the FMU: {'; '.join(unfit)}")
    if not any(ln.startswith("library=/") for ln in lines):
        raise ShimError(f"the interpreter {python} has no shared libpython (built without --enable-shared); "
                        "hosts that are not Python processes could not load it")
    header = ["# The Python runtime that this FMU's shim loads in hosts that are not Python processes,",
              "# recorded by `helicosim build` (orchestrator/shim). Edit `executable` and `library` to move it."]
    return "\n".join(header + lines + [f"python_min={min_version}", f"requires={' '.join(requires)}"]) + "\n"
