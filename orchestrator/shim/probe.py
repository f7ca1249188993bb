"""Describe this Python interpreter to the FMU shim (``fmi2_python_shim.c``).

Run as ``python probe.py MIN_VERSION MODULE...`` (by ``helicosim build`` to record the building
interpreter, and by the shim to ask another interpreter about itself). Prints ``key=value``
lines: ``version``, ``executable``, each candidate shared ``library`` (libpython) in the order
to try, each ``site`` folder (site-packages, the venv's included), and an ``unfit`` line for each
reason the interpreter cannot run the FMU (too old, a module missing, no shared libpython).
Standard library only, no annotations: it must run on an old Python to say that it is too old.
"""
import importlib.util
import os
import site
import sys
import sysconfig


def describe(min_version, modules):
    var = sysconfig.get_config_var
    major_minor = "%d.%d" % sys.version_info[:2]
    lines = [f"version={major_minor}", f"executable={sys.executable}"]
    libraries = []
    names = [n for n in (var("INSTSONAME"), var("LDLIBRARY")) if n and ".so" in n]
    folders = [var("LIBDIR"), var("LIBPL")]
    if var("LIBDIR") and var("MULTIARCH"):
        folders.append(os.path.join(var("LIBDIR"), var("MULTIARCH")))
    for folder in folders:
        for name in names:
            path = os.path.join(folder or "", name)
            if folder and os.path.isfile(path) and path not in libraries:
                libraries.append(path)
    if sys.platform.startswith("linux"):
        # the soname, for the dynamic loader's own search (a distribution's libpython package)
        libraries.append(f"libpython{major_minor}{'d' if hasattr(sys, 'gettotalrefcount') else ''}.so.1.0")
    lines += [f"library={p}" for p in libraries]
    sites = list(site.getsitepackages())
    if site.ENABLE_USER_SITE:
        sites.append(site.getusersitepackages())
    lines += [f"site={p}" for p in sites if os.path.isdir(p)]
    wanted = tuple(int(x) for x in min_version.split("."))
    if sys.version_info[:len(wanted)] < wanted:
        lines.append(f"unfit=Python {major_minor} is older than {min_version}")
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        lines.append(f"unfit=lacks {', '.join(missing)}")
    return lines


if __name__ == "__main__":
    print("\n".join(describe(sys.argv[1] if len(sys.argv) > 1 else "3", sys.argv[2:])))
