"""The compiled-kernel cache (fmus/common/compiled.py): a fresh copy of a kernel module in another
folder (a host extracting an FMU into a new temporary folder) loads the compiled code from the user
cache instead of compiling again; other content compiles anew. Each run is its own process."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from fmus.common import compiled

ROOT = Path(__file__).resolve().parent.parent

KERNEL = textwrap.dedent('''
    from fmus.common.compiled import jit

    @jit
    def kernel(x):
        s = 0.0
        for i in range(x.size):
            s += x[i] * x[i]
        return s
''')

PROBE = textwrap.dedent('''
    import importlib, json, sys
    import numpy as np
    sys.path.insert(0, sys.argv[1])
    mod = importlib.import_module(sys.argv[2])
    value = mod.kernel(np.arange(4.0))
    stats = mod.kernel.stats
    print(json.dumps({"value": value, "hits": sum(stats.cache_hits.values()),
                      "misses": sum(stats.cache_misses.values())}))
''')


def run_copy(tmp_path: Path, folder: str, source: str, cache: Path) -> dict:
    where = tmp_path / folder / "kernel_pkg"
    where.mkdir(parents=True)
    (where / "__init__.py").write_text("")
    (where / "tiny.py").write_text(source)
    env = dict(os.environ, HELICOSIM_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    env.pop("HELICOSIM_COMPILED", None)
    out = subprocess.run([sys.executable, "-c", PROBE, str(tmp_path / folder), "kernel_pkg.tiny"], env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    shutil.rmtree(tmp_path / folder)         # as a host deletes its extraction
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not compiled.COMPILED, reason=f"compiled kernels unavailable: {compiled.FALLBACK_REASON}")
def test_fresh_copy_loads_the_cache_and_new_content_compiles(tmp_path):
    cache = tmp_path / "cache"
    first = run_copy(tmp_path, "extraction_1", KERNEL, cache)
    assert first["value"] == 14.0 and first["hits"] == 0 and first["misses"] == 1
    again = run_copy(tmp_path, "extraction_2", KERNEL, cache)            # another folder, same content
    assert again["value"] == 14.0 and again["hits"] == 1 and again["misses"] == 0
    changed = run_copy(tmp_path, "extraction_3", KERNEL.replace("x[i] * x[i]", "x[i]"), cache)
    assert changed["value"] == 6.0 and changed["hits"] == 0 and changed["misses"] == 1
    # the entries are filed by module name and content digest, not by folder
    assert len([p for p in cache.iterdir() if p.name.startswith("kernel_pkg.tiny_")]) == 2


def test_reference_path_when_switched_off(tmp_path):
    """HELICOSIM_COMPILED=0 (as without numba): jit is the identity and the rotor says it runs the
    reference path."""
    probe = ("from fmus.common import compiled; from fmus.rotor.model import RotorModel; "
             "m = RotorModel(blades=2, stations=4, blade_elements=4, n_modes=4); "
             "print(compiled.COMPILED, compiled.jit(len) is len, m.use_compiled_kernels, '|', m.compiled_status)")
    env = dict(os.environ, HELICOSIM_COMPILED="0", PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    flags, status = out.stdout.strip().split("|")
    assert flags.split() == ["False", "True", "False"]
    assert "reference numpy path" in status and "HELICOSIM_COMPILED=0" in status
