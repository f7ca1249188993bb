"""Main-rotor wake on the airframe: GenHel's interference factors (EK tables) and stabilator schedule.

Source: the Sikorsky GenHel UH-60A model (Howlett, *UH-60A Black Hawk Engineering Simulation
Program*, NASA CR-166309, 1981) as tabulated and used in terragord7/J-GenHel (``GenHel.jl``,
``stabSched.jl``, ``control_mixing.jl``; the tables are in ``fmus/data/uh60a/aero_interaction_genhel.csv``,
see ``SOURCES.md``).

**Wake interference.** The main-rotor wake adds to the air velocity seen by the fuselage and by
the stabilator a velocity proportional to the rotor's mean induced velocity ``v0`` (m/s, positive
down through the disk):

    fuselage:    (u + K_xf v0,  v,  w - K_zf v0)        (body axes, airframe velocity relative to air)
    stabilator:  (u + K_xt v0,  v,  w - K_zt v0)        (added after the fuselage-on-tail terms)

with the factors ``K`` interpolated bilinearly in the wake skew angle relative to the tip-path
plane ``chi = atan(mu_x / |lambda0 - mu_z|) + a1`` (0..100 deg, clamped) and the longitudinal
flapping ``a1 = -beta_1c`` (-6..6 deg, clamped), as GenHel does. ``mu_x`` is the in-plane hub speed
over the tip speed (GenHel uses the longitudinal component only; here the in-plane magnitude, the
same in the symmetric flight of a trim), ``mu_z`` the shaft-axis speed (down positive). GenHel has
no main-rotor wake factor for the fin or the tail rotor, so none is applied there. GenHel's
ground-effect factor is 1 here (out of ground effect).

**Stabilator schedule.** GenHel's incidence schedule (degrees, trailing edge down positive):

    i = 42 + C(coll, V) + V_s(V) + 0.16 (180/pi) q + A(a_y, V),   clamped to [-8, 39] deg
    C = -min(max(V - 30, 0), 50) (0.003286 (min(max(70 - coll, 0), 20) + min(max(50 - coll, 0), 50)) + 0.67)
    V_s = -0.1119 min(max(V - 80, 0), 67),     A = -0.0433 min(V - 30, 30) clamp(a_y, -0.13, 0.13)

with ``V`` the equivalent airspeed in knots, ``coll`` the collective stick in percent, ``q`` the pitch
rate (rad/s) and ``a_y`` the lateral acceleration in g. The collective stick follows from the
main-rotor collective through GenHel's linear mixing, ``theta0_GenHel = 0.156363 coll + 10.1111 deg``
(the collective row of SWASHGAIN x MIXGAIN x LNKGAIN x perc2in plus SWASHBIAS); GenHel's blade pitch
datum is the root of its twist table, the aircraft definition states the offset from the rotor
component's collective datum (``collective_datum_offset_deg``).
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

DEG = math.pi / 180.0
FACTOR_TABLES = ("FKXWFT", "FKZWFT", "FKXH1T", "FKZH1T")   # x/z at the wing-fuselage, x/z at the tail
A1F_GRID_DEG = (-6.0, 0.0, 6.0)

# GenHel collective mixing: blade collective (deg) per percent of collective stick, and its bias.
COLLECTIVE_DEG_PER_PERCENT = 3.5034 * (0.9050 + 1.2990) * 0.2025 * 0.1
COLLECTIVE_BIAS_DEG = 10.1111
KNOT = 0.514444


class MainRotorWake:
    """GenHel EK interference factors of the main-rotor wake (module docstring)."""

    def __init__(self, path: Path):
        tables: dict[str, dict[float, list[tuple[float, float]]]] = {}
        with Path(path).open(newline="") as fh:
            rows = list(csv.reader(ln for ln in fh if ln.strip() and not ln.startswith("#")))
        for name, _unit, x, value in rows[1:]:
            name = name.strip()
            for base in FACTOR_TABLES:
                if name.startswith(base + "_raw_(a1f_deg="):
                    a1f = float(name.split("=")[1].rstrip(")"))
                    tables.setdefault(base, {}).setdefault(a1f, []).append((float(x), float(value)))
        grids = []
        for base in FACTOR_TABLES:
            by_a1f = tables.get(base)
            if by_a1f is None or sorted(by_a1f) != list(A1F_GRID_DEG):
                raise ValueError(f"interference file {str(path)!r} lacks the wake table {base!r} at a1f = "
                                 f"{A1F_GRID_DEG} deg")
            columns = []
            for a1f in A1F_GRID_DEG:
                pts = np.array(sorted(by_a1f[a1f]))
                columns.append(pts[:, 1])
            chi = pts[:, 0]
            grids.append(np.column_stack(columns))          # (n_chi, 3)
        self.chi_deg = chi
        self.a1f_deg = np.array(A1F_GRID_DEG)
        self.factors = np.stack(grids)                      # (4, n_chi, 3)

    def coefficients(self, chi: float, a1f: float) -> np.ndarray:
        """(K_xf, K_zf, K_xt, K_zt) at wake skew ``chi`` and flapping ``a1f`` (rad), clamped to the tables."""
        c = min(max(chi / DEG, self.chi_deg[0]), self.chi_deg[-1])
        a = min(max(a1f / DEG, self.a1f_deg[0]), self.a1f_deg[-1])
        i = int(min(np.searchsorted(self.chi_deg, c, side="right") - 1, self.chi_deg.size - 2))
        j = int(min(np.searchsorted(self.a1f_deg, a, side="right") - 1, self.a1f_deg.size - 2))
        s = (c - self.chi_deg[i]) / (self.chi_deg[i + 1] - self.chi_deg[i])
        r = (a - self.a1f_deg[j]) / (self.a1f_deg[j + 1] - self.a1f_deg[j])
        f = self.factors
        return ((1 - s) * (1 - r) * f[:, i, j] + s * (1 - r) * f[:, i + 1, j]
                + (1 - s) * r * f[:, i, j + 1] + s * r * f[:, i + 1, j + 1])

    def velocities(self, hub_velocity_shaft: np.ndarray, v0: float, beta1c: float, tip_speed: float
                   ) -> tuple[np.ndarray, np.ndarray, float]:
        """Wake velocities added to the fuselage and stabilator air velocities (body-axis
        components (dx, 0, dz) in m/s) and the skew angle chi (rad). ``hub_velocity_shaft``: hub
        velocity relative to the air in frame S (x aft, y starboard, z up)."""
        if v0 == 0.0:
            return np.zeros(3), np.zeros(3), 0.0
        mu_x = math.hypot(hub_velocity_shaft[0], hub_velocity_shaft[1]) / tip_speed
        mu_z = -hub_velocity_shaft[2] / tip_speed            # along the shaft, down positive
        a1f = -beta1c
        chi = math.atan2(mu_x, abs(v0 / tip_speed - mu_z)) + a1f
        kxf, kzf, kxt, kzt = self.coefficients(chi, a1f)
        return np.array([kxf * v0, 0.0, -kzf * v0]), np.array([kxt * v0, 0.0, -kzt * v0]), chi


def collective_stick_percent(theta0_genhel: float) -> float:
    """Collective stick (percent) of a GenHel blade collective (rad), by its linear mixing."""
    return (theta0_genhel / DEG - COLLECTIVE_BIAS_DEG) / COLLECTIVE_DEG_PER_PERCENT


def stabilator_incidence_genhel(collective_percent: float, equivalent_airspeed: float, pitch_rate: float,
                                lateral_acceleration_g: float = 0.0) -> float:
    """GenHel's stabilator schedule (module docstring): incidence in rad, trailing edge down positive.
    ``equivalent_airspeed`` in m/s, ``pitch_rate`` in rad/s."""
    v_kt = equivalent_airspeed / KNOT
    coll = collective_percent
    ay = min(max(lateral_acceleration_g, -0.13), 0.13)
    lateral = -0.0433 * min(v_kt - 30.0, 30.0) * ay
    rate = 0.16 * pitch_rate / DEG
    speed = -0.1119 * min(max(v_kt - 80.0, 0.0), 67.0)
    blend = min(max(v_kt - 30.0, 0.0), 50.0)
    c1 = min(max(70.0 - coll, 0.0), 20.0)
    c2 = min(max(50.0 - coll, 0.0), 50.0)
    collective = -blend * (0.003286 * (c1 + c2) + 0.67)
    incidence = 42.0 + collective + speed + rate + lateral
    return min(max(incidence, -8.0), 39.0) * DEG
