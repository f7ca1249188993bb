"""Build the helicosim FMUs with pythonfmu (docs/design.md, section 9).

For component ``name`` (``fuselage``, ``rotor``, ``inflow``) the build

1. stages the ``fmus`` package under a namespace of its own, ``helicosim_<name>_<sizes>_<digest>``
   (only ``common``, the component's sub-package and ``data``; ``namespace_of``), so that FMUs
   loaded into one process never resolve each other's modules, also two FMUs of one kind with other
   sizes (pythonfmu's builder, as measured for version 0.7);
2. writes a slave script ``<namespace>_slave.py`` that subclasses the component's
   ``slave.py`` class with the structural sizes fixed at build time (blades, stations);
3. runs ``pythonfmu``'s builder with state handling enabled;
4. post-processes ``modelDescription.xml``: SI ``unit`` attributes and ``UnitDefinitions``
   (pythonfmu writes none) and ``ModelStructure/InitialUnknowns`` (without it ``fmpy validate``
   fails);
5. replaces the linux64 binary by the shim of ``orchestrator/shim`` (compiled with the system C
   compiler; pythonfmu's binary moves next to it), so that the FMU loads in hosts that are not
   Python processes; without a compiler it keeps pythonfmu's binary and warns what hosts then need;
6. writes the FMU atomically (temporary file, then rename): a failed build leaves no FMU.
"""
from __future__ import annotations

import importlib
import os
import re
import shutil
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

COMPONENTS = ("fuselage", "rotor", "inflow")
# What the FMUs' Python must have: the oldest version (fmus/common/config.py reads TOML with the
# standard library's tomllib, new in 3.11) and the modules beyond the standard library.
PYTHON_MIN = "3.11"
PYTHON_REQUIRES = ("numpy", "scipy")
SOURCE_ROOT = Path(__file__).resolve().parent.parent / "fmus"

# SI base-unit exponents of the named units; compound units are parsed ("N.m/rad", "kg.m2", "m/s2").
_DERIVED = {
    "m": {"m": 1}, "s": {"s": 1}, "kg": {"kg": 1}, "rad": {"rad": 1}, "K": {"K": 1}, "deg": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2}, "J": {"kg": 1, "m": 2, "s": -2}, "W": {"kg": 1, "m": 2, "s": -3},
    "Pa": {"kg": 1, "m": -1, "s": -2}, "Hz": {"s": -1},
}
_FACTOR = re.compile(r"^([A-Za-z]+)(-?\d+)?$")


def base_unit_exponents(unit: str) -> dict[str, int]:
    """SI base-unit exponents of ``unit`` (FMI 2.0 BaseUnit attributes); "1" is dimensionless."""
    total: dict[str, int] = {}
    parts = unit.split("/")
    if len(parts) > 2 or not unit:
        raise BuildError(f"unit {unit!r}: write it as 'a.b/c.d' with SI symbols")
    for sign, part in zip((1, -1), parts):
        for factor in part.split("."):
            if factor == "1":
                continue
            m = _FACTOR.match(factor)
            if not m or m.group(1) not in _DERIVED:
                raise BuildError(f"unit {unit!r}: {factor!r} is not a known SI symbol ({', '.join(_DERIVED)})")
            power = int(m.group(2) or 1) * sign
            for base, e in _DERIVED[m.group(1)].items():
                total[base] = total.get(base, 0) + e * power
    return {k: v for k, v in total.items() if v}


class BuildError(RuntimeError):
    """The FMU could not be built; the message says why."""


class ShimWarning(UserWarning):
    """The FMU was built without the shim (or without a recorded interpreter); hosts that are not
    Python processes then need what the message says."""


def _component_package(name: str, source_root: Path) -> Path:
    pkg = source_root / name
    if not (pkg / "slave.py").is_file():
        raise BuildError(f"component {name!r}: {pkg / 'slave.py'} does not exist")
    return pkg


def namespace_of(name: str, sizes: dict[str, int], source_root: Path = SOURCE_ROOT) -> str:
    """The FMU's package namespace (and model identifier): ``helicosim_<name>``, the structural sizes
    and a digest of the sources. FMUs of one kind with other sizes or sources then never share modules
    when loaded into one process (pythonfmu imports the slave by module name, and a module of the same
    name already imported would be reused, with its sizes)."""
    tag = "".join(f"_{k[0]}{v}" for k, v in sorted(sizes.items()))
    return f"helicosim_{name}{tag}_{source_fingerprint(name, source_root)[:10]}"


def _stage(name: str, stage_dir: Path, sizes: dict[str, int], source_root: Path) -> tuple[Path, Path, str]:
    namespace = namespace_of(name, sizes, source_root)
    pkg_dir = stage_dir / namespace
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    pkg_dir.mkdir()
    shutil.copy2(source_root / "__init__.py", pkg_dir / "__init__.py")
    for sub in ("common", name, "data"):
        if (source_root / sub).exists():
            shutil.copytree(source_root / sub, pkg_dir / sub, ignore=ignore)
    class_name = _slave_class_name(source_root / name / "slave.py")
    script = stage_dir / f"{namespace}_slave.py"
    script.write_text(
        f'"""helicosim {name} FMU entry point, generated by `helicosim build`."""\n'
        "import ctypes\n\n"
        f"from {namespace}.{name}.slave import {class_name} as _ComponentSlave\n\n"
        "# pythonfmu 0.7 releases one reference to this module's globals per instantiation that it\n"
        "# never took (see fmus/common/slave_base.py); this one covers the first instance.\n"
        "ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))\n\n\n"
        f"class {class_name}Built(_ComponentSlave):\n"
        f"    structural_sizes = {dict(sizes)!r}\n"
        f"    model_name = {namespace!r}\n"
        f"    compensate_pythonfmu_dict_release = True\n")
    return script, pkg_dir, class_name


def _slave_class_name(slave_py: Path) -> str:
    import ast

    tree = ast.parse(slave_py.read_text())
    names = [n.name for n in tree.body if isinstance(n, ast.ClassDef)]
    if len(names) != 1:
        raise BuildError(f"{slave_py} must define exactly one slave class, found {names}")
    return names[0]


def _units_of(script: Path) -> dict[str, str]:
    """Variable name -> unit, from the staged slave's model (imported from the stage)."""
    sys.path.insert(0, str(script.parent))
    try:
        mod = importlib.import_module(script.stem)
        cls = [c for c in vars(mod).values() if isinstance(c, type) and c.__name__.endswith("Built")][0]
        model = cls.model_class(**cls.structural_sizes)
        names = [v.name for v in model.variables()]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise BuildError(f"{cls.model_class.__name__} declares the variable names {duplicates} more than once; "
                             "FMI names must be unique")
        return {v.name: v.unit for v in model.variables()}
    finally:
        sys.path.remove(str(script.parent))
        for key in [k for k in sys.modules if k == script.stem or k.startswith(script.stem.replace("_slave", ""))]:
            del sys.modules[key]


def _postprocess(model_description: bytes, units: dict[str, str]) -> bytes:
    root = ET.fromstring(model_description)
    used = sorted({u for u in units.values() if u})
    children = list(root)
    if used:
        unit_defs = ET.Element("UnitDefinitions")
        for u in used:
            el = ET.SubElement(unit_defs, "Unit", name=u)
            attrs = {k: str(v) for k, v in base_unit_exponents(u).items()}
            if u == "deg":
                attrs["factor"] = repr(3.141592653589793 / 180.0)
            ET.SubElement(el, "BaseUnit", attrs)
        # FMI 2.0 order: ... UnitDefinitions, TypeDefinitions, LogCategories, DefaultExperiment,
        # VendorAnnotations, ModelVariables
        first_after = next(i for i, c in enumerate(children)
                           if c.tag in ("TypeDefinitions", "LogCategories", "DefaultExperiment",
                                        "VendorAnnotations", "ModelVariables"))
        root.insert(first_after, unit_defs)
    variables = root.find("ModelVariables")
    output_indices = []
    for index, sv in enumerate(variables, start=1):
        real = sv.find("Real")
        unit = units.get(sv.get("name"), "")
        if real is not None and unit:
            real.set("unit", unit)
        if sv.get("causality") == "output":
            output_indices.append(index)
    structure = root.find("ModelStructure")
    for old in structure.findall("InitialUnknowns"):
        structure.remove(old)
    if output_indices:
        init = ET.SubElement(structure, "InitialUnknowns")
        for i in output_indices:
            ET.SubElement(init, "Unknown", index=str(i))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def source_fingerprint(name: str, source_root: Path = SOURCE_ROOT) -> str:
    """SHA-256 of every file an FMU of ``name`` ships (common, the component, data) and of the C shim
    that becomes its binary (a changed shim rebuilds the on-demand FMUs too)."""
    import hashlib

    digest = hashlib.sha256()
    shim = Path(__file__).resolve().parent / "shim"
    for f in sorted(shim.glob("*")) if shim.is_dir() else []:
        if f.is_file() and f.suffix in (".c", ".py"):
            digest.update(f.name.encode())
            digest.update(f.read_bytes())
    for sub in ("common", name, "data"):
        for f in sorted((source_root / sub).rglob("*")):
            if f.is_file() and "__pycache__" not in f.parts and f.suffix != ".pyc":
                digest.update(str(f.relative_to(source_root)).encode())
                digest.update(f.read_bytes())
    return digest.hexdigest()


def build_fmu(name: str, out_dir: str | Path = ".", sizes: dict[str, int] | None = None,
              source_root: Path = SOURCE_ROOT, shim: bool | None = None) -> Path:
    """Build ``<out_dir>/<name>.fmu``; returns its path. ``sizes``: e.g. {"blades": 4, "stations": 20}.
    ``shim``: True requires the linux64 shim (BuildError without a working C compiler), False keeps
    pythonfmu's binary, None (default) uses the shim when a C compiler works and warns (ShimWarning)
    when not."""
    from pythonfmu.builder import FmuBuilder

    if name not in COMPONENTS and source_root == SOURCE_ROOT:
        raise BuildError(f"component {name!r} is unknown; choose from {', '.join(COMPONENTS)}")
    _component_package(name, source_root)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{name}.fmu"
    # The staged package has the FMU's namespace, which a loaded FMU of this kind may already have
    # imported in this process (with its own structural sizes and the paths of its own extraction,
    # perhaps deleted by its host): drop those modules from sys.modules before the stage is imported,
    # and the stage's afterwards, so that the build and every later instantiation import their own
    # copy. Loaded instances keep the module objects they hold.
    namespace = f"helicosim_{name}"
    for key in [k for k in sys.modules if k.startswith(namespace)]:
        del sys.modules[key]
    try:
        return _build_staged(name, target, sizes, source_root, FmuBuilder, shim)
    finally:
        for key in [k for k in sys.modules if k.startswith(namespace)]:
            del sys.modules[key]


def _shim_files(name: str, shim: bool | None) -> dict[str, bytes] | None:
    """The files that join binaries/linux64 ("shim": the FMU's new <id>.so, the runtime record and the
    probe), or None for pythonfmu's binary alone."""
    from . import shim as shim_module

    if shim is False:
        return None
    compiler = shim_module.find_c_compiler()
    if compiler is None:
        reason = "no C compiler found ($CC, or cc, gcc, clang on PATH)"
    else:
        try:
            compiled = shim_module.compile_shim(compiler)
        except shim_module.ShimError as exc:
            reason = str(exc)
        else:
            files = {"shim": compiled, shim_module.PROBE_NAME: shim_module.PROBE_SOURCE.read_bytes()}
            try:
                files[shim_module.RECORD_NAME] = shim_module.runtime_record(
                    sys.executable, PYTHON_MIN, list(PYTHON_REQUIRES)).encode()
            except shim_module.ShimError as exc:
                if shim:
                    raise BuildError(f"{name}.fmu: {exc}") from exc
                # The shim still finds an interpreter given by the user or on PATH.
                warnings.warn(ShimWarning(f"{name}.fmu: {exc}; the FMU records no interpreter, so hosts that "
                                          "are not Python processes need HELICOSIM_PYTHON or a fitting python3 "
                                          "on PATH"), stacklevel=4)
                files[shim_module.RECORD_NAME] = (f"# no interpreter recorded: {exc}\n"
                                                  f"python_min={PYTHON_MIN}\nrequires={' '.join(PYTHON_REQUIRES)}\n"
                                                  ).encode()
            return files
    if shim:
        raise BuildError(f"{name}.fmu: the linux64 shim cannot be built: {reason}")
    warnings.warn(ShimWarning(f"{name}.fmu keeps pythonfmu's linux64 binary ({reason}): "
                              f"{shim_module.NO_SHIM_HOST_NEEDS}"), stacklevel=4)
    return None


def _build_staged(name: str, target: Path, sizes, source_root: Path, FmuBuilder, shim: bool | None) -> Path:
    from . import shim as shim_module

    out_dir = target.parent
    with tempfile.TemporaryDirectory(prefix=f"helicosim_build_{name}_") as tmp:
        tmp = Path(tmp)
        stage = tmp / "stage"
        stage.mkdir()
        script, pkg_dir, _ = _stage(name, stage, sizes or {}, source_root)
        units = _units_of(script)
        raw = tmp / f"{name}_raw.fmu"
        cwd = os.getcwd()
        try:
            FmuBuilder.build_FMU(script, dest=raw, project_files=[pkg_dir],
                                 canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                                 canHandleVariableCommunicationStepSize=True)
        except Exception as exc:
            raise BuildError(f"pythonfmu could not build {name}.fmu: {exc}") from exc
        finally:
            os.chdir(cwd)                 # the namespace's modules are dropped by build_fmu
            if str(stage) in sys.path:
                sys.path.remove(str(stage))
        with zipfile.ZipFile(raw) as zin:
            binaries = [n for n in zin.namelist() if n.startswith("binaries/")]
        if not any(n.endswith((".so", ".dll")) for n in binaries):
            raise BuildError(f"pythonfmu produced {name}.fmu without platform binaries; check the pythonfmu "
                             "installation (its resources/binaries folder)")
        linux = [n for n in binaries if n.startswith("binaries/linux64/") and n.endswith(".so")]
        extra = _shim_files(name, shim) if len(linux) == 1 else None
        if shim and extra is None:
            raise BuildError(f"{name}.fmu: pythonfmu wrote {len(linux)} linux64 binaries, the shim needs one")
        partial = out_dir / f".{name}.fmu.partial"
        try:
            with zipfile.ZipFile(raw) as zin, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zout:
                for item in zin.infolist():
                    data = zin.read(item.filename)
                    if item.filename == "modelDescription.xml":
                        data = _postprocess(data, units)
                    if extra and item.filename == linux[0]:
                        # pythonfmu's binary under its own name, the shim under the FMU's
                        folder = item.filename.rsplit("/", 1)[0]
                        for arcname, content in ((shim_module.WRAPPER_NAME, data),
                                                 (shim_module.RECORD_NAME, extra[shim_module.RECORD_NAME]),
                                                 (shim_module.PROBE_NAME, extra[shim_module.PROBE_NAME])):
                            info = zipfile.ZipInfo(f"{folder}/{arcname}", date_time=item.date_time)
                            info.external_attr = item.external_attr
                            info.compress_type = zipfile.ZIP_DEFLATED
                            zout.writestr(info, content)
                        data = extra["shim"]
                    zout.writestr(item, data)
            os.replace(partial, target)
        finally:
            partial.unlink(missing_ok=True)
    return target
