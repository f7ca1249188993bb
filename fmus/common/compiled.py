"""Optional compiled kernels: numba when it imports, the reference numpy/Python path otherwise
(docs/design.md, "Compiled hot path").

``jit(func)`` (or ``jit(**options)(func)``) returns a numba ``njit`` dispatcher with the on-disk cache
enabled when numba is available and compiled kernels are not switched off, else ``func`` unchanged,
so a kernel module is importable, and testable against its reference, on a machine without numba.
``COMPILED`` says which; ``FALLBACK_REASON`` says why not (for the FMU log).

Switch: the environment variable ``HELICOSIM_COMPILED=0`` forces the reference path (tests compare
both paths in one process by calling the reference functions directly, not through this switch).

The compiled-code cache lives in a stable user cache, ``HELICOSIM_CACHE_DIR`` or
``$XDG_CACHE_HOME/helicosim/numba`` (``~/.cache/helicosim/numba``), never inside an FMU: hosts
extract an FMU into a fresh temporary folder at every load, and a cache there would recompile every
time (and an FMU handed to a user must not carry pickled cache files).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable


def cache_dir() -> Path:
    """The stable user cache folder of compiled kernels."""
    explicit = os.environ.get("HELICOSIM_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "helicosim" / "numba"


def _load_numba() -> tuple[Any, str]:
    if os.environ.get("HELICOSIM_COMPILED", "1").strip().lower() in ("0", "false", "no", "off"):
        return None, "compiled kernels switched off (HELICOSIM_COMPILED=0)"
    os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir()))
    try:
        import numba  # noqa: PLC0415  (optional dependency)
    except Exception as exc:  # ImportError, or a broken llvmlite
        return None, f"numba is not importable ({type(exc).__name__}: {exc}); using the reference numpy path"
    # a host that imported numba before us read NUMBA_CACHE_DIR already: set the folder directly
    if not getattr(numba.config, "CACHE_DIR", ""):
        numba.config.CACHE_DIR = str(cache_dir())
    return numba, ""


_numba, FALLBACK_REASON = _load_numba()
COMPILED: bool = _numba is not None


def jit(func: Callable | None = None, **options: Any):
    """``numba.njit(cache=True, **options)`` when compiled kernels are on, else the identity."""
    def wrap(f: Callable) -> Callable:
        if _numba is None:
            return f
        options.setdefault("cache", True)
        return _numba.njit(**options)(f)

    return wrap(func) if func is not None else wrap
