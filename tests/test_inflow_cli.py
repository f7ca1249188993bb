"""``helicosim inflow``: the prescribed-loading run writes a consistent CSV and PNG, or nothing.

Reference for the numbers: momentum theory (the revolution-mean lambda0 of the steady march is
C_T / (2 V_T) exactly for any loading, references/aerodynamics_and_inflow.md 5.1) and the
Pitt-Peters closed-form gradient (15 pi / 32) tan(chi / 2) for thrust-only loading.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from fmus.common.interpolation import read_csv_table
from orchestrator.cli import main


def _comments(path) -> dict:
    values = {}
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            for token in line[1:].split():
                key, sep, value = token.partition("=")
                if sep:
                    values[key] = value
    return values


def test_inflow_command_writes_csv_and_png(tmp_path, capsys):
    out = tmp_path / "disk.csv"
    code = main(["inflow", "--model", "pitt-peters", "--ct", "0.0064", "--mu", "0.15", "--shaft-angle-deg", "-3",
                 "--stations", "20", "--out", str(out), "--grid-radial", "6", "--grid-azimuth", "13"])
    assert code == 0
    png = tmp_path / "disk.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    header, data = read_csv_table(out)
    assert header == ["r/R [-]", "psi [deg]", "x_S/R [-]", "y_S/R [-]", "lambda_i/(Omega R) [-]", "lambda_i [m/s]"]
    assert data.shape == (6 * 13, 6)
    np.testing.assert_allclose(data[:, 5], data[:, 4] * 27.0 * 8.178, rtol=1e-8)
    info = _comments(out)
    lam0, lam1c = float(info["lambda0"]), float(info["lambda1c"])
    chi = math.radians(float(info["chi_deg"]))
    mu, lam_f = 0.15, 0.15 * math.tan(math.radians(3.0))
    # Momentum: lambda0 = C_T / (2 sqrt(mu^2 + (lambda_f + lambda0)^2)); 1e-6 relative (converged to 1e-7).
    assert lam0 == pytest.approx(0.0064 / (2.0 * math.hypot(mu, lam_f + lam0)), rel=1e-6)
    assert lam1c / lam0 == pytest.approx(15.0 * math.pi / 32.0 * math.tan(chi / 2.0), rel=1e-5)
    # The CSV field is lambda0 + lambda1c r cos psi + lambda1s r sin psi for Pitt-Peters.
    r, psi = data[:, 0], np.radians(data[:, 1])
    np.testing.assert_allclose(data[:, 4], lam0 + lam1c * r * np.cos(psi) + float(info["lambda1s"]) * r * np.sin(psi),
                               rtol=1e-6, atol=1e-9)
    assert str(out) in capsys.readouterr().out


def test_inflow_command_peters_he_with_harmonic_loading(tmp_path):
    """Lift moved to the retreating side (1s = -0.3) gives more inflow there (lambda1s < 0)."""
    out = tmp_path / "ph.csv"
    plot = tmp_path / "map.png"
    code = main(["inflow", "--highest-harmonic", "4", "--mu", "0.2", "--shaft-angle-deg", "-4", "--harmonic", "1s=-0.3",
                 "--stations", "16", "--out", str(out), "--plot", str(plot), "--grid-radial", "5", "--grid-azimuth", "9"])
    assert code == 0 and plot.is_file()
    info = _comments(out)
    assert float(info["lambda1s"]) < 0.0 < float(info["lambda1c"])


@pytest.mark.parametrize("extra,message", [
    (["--harmonic", "1x=0.2"], "--harmonic '1x=0.2'"),
    (["--step-deg", "5"], "--step-deg 5.0"),
    (["--highest-harmonic", "13"], "highest_harmonic = 13"),
    (["--max-revs", "2", "--tol", "1e-15"], "did not reach a steady state"),
])
def test_inflow_command_errors_leave_no_files(tmp_path, capsys, extra, message):
    out = tmp_path / "bad.csv"
    code = main(["inflow", "--out", str(out), "--stations", "10"] + extra)
    assert code == 1
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_inflow_command_failure_while_writing_leaves_no_files(tmp_path, monkeypatch, capsys):
    """A failure after the CSV text is written (here: the plot) removes the partial files."""
    from orchestrator.commands import inflow as command

    def broken_plot(*_args, **_kwargs):
        raise RuntimeError("plot backend unavailable")

    monkeypatch.setattr(command, "_plot", broken_plot)
    code = main(["inflow", "--model", "uniform", "--stations", "8", "--out", str(tmp_path / "x.csv")])
    assert code == 1
    assert "plot backend unavailable" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
