"""Result files: CSV with a header of names and units, written completely or not at all.

``write_csv_atomic`` writes to a temporary file in the target folder and renames it over the
target only when every row is written, so a failed or interrupted run leaves no half file.
"""
from __future__ import annotations

import csv
import os
import tempfile
from pathlib import Path
from typing import Sequence

import numpy as np


def header_cell(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


def write_csv_atomic(path: str | Path, names: Sequence[str], units: Sequence[str], rows: np.ndarray,
                     comments: Sequence[str] = ()) -> Path:
    """Write ``rows`` (n x len(names)) under a header ``name [unit]``; returns the path."""
    path = Path(path)
    rows = np.asarray(rows, dtype=float)
    if rows.ndim != 2 or rows.shape[1] != len(names):
        raise ValueError(f"{path}: {len(names)} columns named but rows have shape {rows.shape}")

    def write(tmp: str) -> None:
        with open(tmp, "w", newline="") as fh:
            for c in comments:
                fh.write(f"# {c}\n")
            writer = csv.writer(fh)
            writer.writerow([header_cell(n, u) for n, u in zip(names, units)])
            for row in rows:
                writer.writerow([repr(float(x)) for x in row])

    return write_atomic_via(path, write)


def write_atomic_via(path: str | Path, writer) -> Path:
    """Call ``writer(tmp_path)`` then rename to ``path`` (for PNGs and other files)."""
    return write_all_atomic([(path, writer)])[0]


def write_all_atomic(items) -> list[Path]:
    """For each ``(path, writer)``: ``writer(tmp)`` into a temporary file beside ``path``; only when
    every one is written are they renamed over their targets, so either all files appear or none.
    The files get the permissions of an ordinary file (0666 less the umask)."""
    umask = os.umask(0)
    os.umask(umask)
    temps: list[tuple[str, Path]] = []
    try:
        for path, writer in items:
            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
            os.close(fd)
            temps.append((tmp, path))
            os.chmod(tmp, 0o666 & ~umask)       # mkstemp makes the file private; results are ordinary files
            writer(tmp)
        for tmp, path in temps:
            os.replace(tmp, path)
    except BaseException:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        raise
    return [path for _, path in temps]


def check_writable(path: str | Path, what: str = "output") -> Path:
    """Fail before a long run, not after it: the folder of ``path`` must exist (or be creatable)
    and accept a file; ``path`` itself must not be a folder."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{what} {str(path)!r} is a folder; give a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".check", dir=path.parent)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ValueError(f"{what} {str(path)!r} cannot be written: {exc.strerror or exc}") from None
    return path


def write_json_atomic(path: str | Path, document) -> Path:
    """A JSON document, written completely or not at all."""
    import json

    text = json.dumps(document, indent=1, allow_nan=True)

    def write(tmp: str) -> None:
        with open(tmp, "w") as fh:
            fh.write(text + "\n")

    return write_atomic_via(path, write)


def write_text_atomic(path: str | Path, text: str) -> Path:
    def write(tmp: str) -> None:
        with open(tmp, "w") as fh:
            fh.write(text)

    return write_atomic_via(path, write)


def read_result_csv(path: str | Path) -> tuple[list[str], list[str], np.ndarray]:
    """Read a file written by ``write_csv_atomic``: (names, units, data)."""
    names, units = [], []
    with open(path, newline="") as fh:
        lines = [line for line in fh if not line.startswith("#")]
    reader = csv.reader(lines)
    header = next(reader)
    for cell in header:
        if cell.endswith("]") and " [" in cell:
            n, u = cell[:-1].rsplit(" [", 1)
        else:
            n, u = cell, ""
        names.append(n)
        units.append(u)
    data = np.array([[float(x) for x in row] for row in reader], dtype=float)
    return names, units, data.reshape(-1, len(names))
