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
time (and an FMU handed to a user must not carry pickled cache files). numba's own user-folder
locator files a module's cache under a hash of the module's folder, which is new at every
extraction; the kernels of this package are filed instead under their module's name and the SHA-256
of their source file's content (``ContentCacheLocator``), so every extraction of one FMU shares one
cache entry (numba checks the same content hash as its source stamp). The module name is part of
the key because a cache entry records it (numba re-imports that module to rebuild the kernel's
environment); an FMU's namespace, ``helicosim_<name>_<sizes>_<digest>``, is the same at every
extraction, and the in-process package has its own entry. Functions of other packages keep numba's
own locators.
"""
from __future__ import annotations

import hashlib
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
        # the cache holds numba's pickled index: a folder of the user's own (0700 when we create it)
        os.makedirs(cache_dir(), mode=0o700, exist_ok=True)
    except OSError:
        pass                               # numba reports an unusable cache itself and runs uncached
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
# functions compiled through ``jit`` carry this attribute; the locator (installed once per process,
# by whichever copy of this module, in-process or of an FMU namespace, is imported first) tests it
_MARK = "_helicosim_content_cache"


def _content_digest(path: str) -> str:
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()[:24]


ContentCacheLocator = None     # the locator class once installed (numba present)


def _install_locator() -> None:
    global ContentCacheLocator
    from numba.core import caching  # noqa: PLC0415

    class ContentCacheLocator(caching.UserProvidedCacheLocator):
        """Cache folder ``<cache_dir>/<module name>_<sha256 of the source>``: independent of where
        the source file lies (a fresh FMU extraction reuses the entry)."""

        def __init__(self, py_func, py_file):
            super().__init__(py_func, py_file)
            self._cache_path = str(cache_dir() / f"{py_func.__module__}_{_content_digest(py_file)}")

        @classmethod
        def from_function(cls, py_func, py_file):
            if not getattr(py_func, _MARK, False) or not os.path.exists(py_file):
                return None
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()
            except OSError:
                return None
            return self

    installed = [c for c in caching.CacheImpl._locator_classes if c.__name__ == "ContentCacheLocator"]
    if installed:       # another copy of this module (an FMU namespace) was first: use its class
        ContentCacheLocator = installed[0]
    else:
        caching.CacheImpl._locator_classes.insert(0, ContentCacheLocator)


if _numba is not None:
    try:
        _install_locator()
    except Exception:  # noqa: BLE001  (a numba without this internal API: its own locators, recompiling per extraction)
        pass


def jit(func: Callable | None = None, **options: Any):
    """``numba.njit(cache=True, **options)`` when compiled kernels are on, else the identity."""
    def wrap(f: Callable) -> Callable:
        if _numba is None:
            return f
        options.setdefault("cache", True)
        options.setdefault("error_model", "numpy")
        setattr(f, _MARK, True)
        return _numba.njit(**options)(f)

    return wrap(func) if func is not None else wrap
