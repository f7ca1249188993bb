"""What `helicosim build` puts in binaries/linux64 with and without a C compiler (orchestrator/shim).

With a compiler the FMU's binary is the shim, pythonfmu's binary sits next to it unchanged, and the
record names this interpreter; without one (CC empty, or a compiler that fails) the FMU keeps
pythonfmu's binary and the build warns what a host then needs, or fails when the shim is required.
The win64 binary is pythonfmu's in every case.
"""
from __future__ import annotations

import os
import sys
import zipfile
from pathlib import Path

import pytest

import pythonfmu
from orchestrator import shim as shim_module
from orchestrator.fmu_build import BuildError, ShimWarning, build_fmu

PYTHONFMU_BINARIES = Path(pythonfmu.__file__).parent / "resources" / "binaries"


def _binaries(fmu: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(fmu) as z:
        return {n: z.read(n) for n in z.namelist() if n.startswith("binaries/") and not n.endswith("/")}


def _fmu_binary(files: dict[str, bytes], platform: str, suffix: str) -> bytes:
    names = [n for n in files if n.startswith(f"binaries/{platform}/helicosim_") and n.endswith(suffix)]
    assert len(names) == 1, files.keys()
    return files[names[0]]


def test_without_a_compiler_the_fmu_keeps_pythonfmus_binary_and_says_what_hosts_need(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "")
    with pytest.warns(ShimWarning, match=r"no C compiler.*LD_PRELOAD=<the libpython3\.X\.so"):
        fmu = build_fmu("fuselage", tmp_path)
    files = _binaries(fmu)
    assert _fmu_binary(files, "linux64", ".so") == (PYTHONFMU_BINARIES / "linux64" / "libpythonfmu-export.so").read_bytes()
    assert not any(n.endswith((shim_module.RECORD_NAME, shim_module.WRAPPER_NAME)) for n in files)
    with pytest.raises(BuildError, match="shim cannot be built: no C compiler"):
        build_fmu("fuselage", tmp_path / "required", shim=True)
    assert not (tmp_path / "required" / "fuselage.fmu").exists()


def test_a_failing_compiler_falls_back_with_its_message(tmp_path, monkeypatch):
    broken = tmp_path / "broken-cc"
    broken.write_text("#!/bin/sh\necho 'broken-cc: cannot compile today' >&2\nexit 1\n")
    broken.chmod(0o755)
    monkeypatch.setenv("CC", str(broken))
    with pytest.warns(ShimWarning, match="cannot compile today"):
        build_fmu("fuselage", tmp_path / "auto")
    with pytest.raises(BuildError, match="cannot compile today"):
        build_fmu("fuselage", tmp_path / "required", shim=True)


@pytest.mark.skipif(shim_module.find_c_compiler() is None, reason="no C compiler ($CC, cc, gcc or clang)")
def test_with_a_compiler_the_shim_is_the_binary_and_records_this_interpreter(tmp_path):
    files = _binaries(build_fmu("fuselage", tmp_path, shim=True))
    wrapper = (PYTHONFMU_BINARIES / "linux64" / "libpythonfmu-export.so").read_bytes()
    shim = _fmu_binary(files, "linux64", ".so")
    assert shim != wrapper and shim.startswith(b"\x7fELF") and b"_Py_NoneStruct" not in shim
    assert files[f"binaries/linux64/{shim_module.WRAPPER_NAME}"] == wrapper
    assert _fmu_binary(files, "win64", ".dll") == (PYTHONFMU_BINARIES / "win64" / "pythonfmu-export.dll").read_bytes()
    record = dict(ln.split("=", 1) for ln in files[f"binaries/linux64/{shim_module.RECORD_NAME}"].decode().splitlines()
                  if "=" in ln and not ln.startswith("#"))
    assert record["executable"] == sys.executable
    assert record["version"] == "%d.%d" % sys.version_info[:2]
    assert record["python_min"] == "3.11" and record["requires"] == "numpy scipy"
    libraries = [ln.split("=", 1)[1] for ln in files[f"binaries/linux64/{shim_module.RECORD_NAME}"].decode().splitlines()
                 if ln.startswith("library=/")]
    assert libraries and all(os.path.isfile(p) for p in libraries)


def test_the_probe_names_what_an_interpreter_lacks():
    with pytest.raises(shim_module.ShimError, match=r"older than 99\.0; lacks no_such_module_for_helicosim"):
        shim_module.runtime_record(sys.executable, "99.0", ["numpy", "no_such_module_for_helicosim"])
    with pytest.raises(shim_module.ShimError, match="could not be asked about itself"):
        shim_module.runtime_record("/nonexistent/python3", "3.11", [])
