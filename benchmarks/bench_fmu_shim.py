"""Sizes and load times of the FMUs with the linux64 shim (orchestrator/shim) against pythonfmu's binary.

For fuselage, rotor and inflow (B = 4, K = 20) built both ways:
- ``fmu_bytes`` / ``linux64_bytes``: the FMU file and its binaries/linux64 folder;
- ``c_host_load_s``: wall time of a process of the minimal C host (tests/fmi2_host.c) that loads the
  FMU, instantiates it, runs SetupExperiment, Enter/ExitInitializationMode, Terminate and
  FreeInstance and exits; the shim FMU with an environment scrubbed of every Python variable and
  PATH=/usr/bin:/bin, pythonfmu's binary with LD_PRELOAD=<libpython> and the venv's bin first on
  PATH (what it needs). Best of ``REPEATS`` runs: the machine may be shared; ``c_host_exit_status``
  lists the exit statuses seen (-6: the process aborted at exit, after every FMI call succeeded);
- ``fmpy_instantiate_s``: the same sequence through fmpy in this process (best of ``REPEATS``);
- ``fmpy_get_real_us``: one fmi2GetReal of one value through fmpy's low-level API (best of 5
  batches of 2000 calls), which shows the cost of the shim's forwarding on the thinnest call.
Prints one JSON object.
"""
from __future__ import annotations

import ctypes
import json
import platform
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from orchestrator import shim as shim_module  # noqa: E402
from orchestrator.fmu_build import build_fmu  # noqa: E402

REPEATS = 7
SIZES = {"fuselage": {}, "rotor": {"blades": 4, "stations": 20}, "inflow": {"blades": 4, "stations": 20}}


def _extract(fmu: Path, folder: Path):
    from fmpy import read_model_description

    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
        linux = sum(i.file_size for i in z.infolist() if i.filename.startswith("binaries/linux64/"))
    md = read_model_description(str(fmu))
    return md, linux


def _c_host_seconds(host: Path, folder: Path, md, env: dict, work: Path) -> tuple[float, list[int]]:
    so = folder / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    script = work / "load.txt"
    script.write_text(f"load 0 {so}\ninstantiate 0 x {md.guid} {(folder / 'resources').as_uri()} 0\nsetup 0 0\n"
                      "enter 0\nexit 0\nterminate 0\nfree 0\n")
    best, exits = float("inf"), []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        done = subprocess.run([str(host), str(script)], env=env, cwd=work, capture_output=True, text=True)
        best = min(best, time.perf_counter() - t0)
        exits.append(done.returncode)
        # pythonfmu's own binary corrupts the heap at process exit (SIGABRT, -6) after every FMI call
        # succeeded; any other failure is an error
        if done.returncode not in (0, -6) or "status " in done.stdout or "NULL" in done.stdout:
            raise RuntimeError(f"C host failed on {so}: {done.stdout}{done.stderr}")
    return best, sorted(set(exits))


def _fmpy(folder: Path, md) -> tuple[float, float]:
    from fmpy.fmi2 import FMU2Slave

    best = float("inf")
    for k in range(REPEATS):
        t0 = time.perf_counter()
        s = FMU2Slave(guid=md.guid, unzipDirectory=str(folder), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f"b{k}")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        best = min(best, time.perf_counter() - t0)
        if k < REPEATS - 1:
            s.terminate()
            s.freeInstance()
    out = next(v.valueReference for v in md.modelVariables if v.causality == "output")
    vr, value = (ctypes.c_uint * 1)(out), (ctypes.c_double * 1)()
    get = s.fmi2GetReal
    per_call = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(2000):
            get(s.component, vr, 1, value)
        per_call = min(per_call, (time.perf_counter() - t0) / 2000)
    s.terminate()
    s.freeInstance()
    return best, per_call


def main() -> None:
    compiler = shim_module.find_c_compiler()
    if compiler is None:
        print(json.dumps({"error": "no C compiler: the shim and the C host cannot be built"}))
        return
    probe = [ln.split("=", 1)[1] for ln in shim_module.runtime_record(sys.executable, "3.11", []).splitlines()
             if ln.startswith("library=/")]
    results: dict = {"python": platform.python_version(), "machine": platform.machine(), "repeats": REPEATS,
                     "components": {}}
    with tempfile.TemporaryDirectory(prefix="bench_fmu_shim_") as tmp:
        tmp = Path(tmp)
        host = tmp / "fmi2_host"
        subprocess.run([*compiler, "-O1", f"-I{shim_module.fmi2_headers()}", "-o", str(host),
                        str(Path(__file__).resolve().parents[1] / "tests" / "fmi2_host.c"), "-ldl"], check=True)
        clean = {"PATH": "/usr/bin:/bin", "HOME": str(tmp)}
        preload = {"PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin", "HOME": str(tmp), "LD_PRELOAD": probe[0]}
        for name, sizes in SIZES.items():
            entry = {}
            for kind, use_shim, env in (("shim", True, clean), ("pythonfmu", False, preload)):
                fmu = build_fmu(name, tmp / kind / name, sizes, shim=use_shim)
                folder = tmp / kind / f"{name}_x"
                md, linux = _extract(fmu, folder)
                fmpy_s, get_s = _fmpy(folder, md)
                load_s, exits = _c_host_seconds(host, folder, md, env, tmp)
                entry[kind] = {"fmu_bytes": fmu.stat().st_size, "linux64_bytes": linux,
                               "c_host_load_s": round(load_s, 4), "c_host_exit_status": exits,
                               "fmpy_instantiate_s": round(fmpy_s, 4), "fmpy_get_real_us": round(get_s * 1e6, 2)}
            results["components"][name] = entry
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
