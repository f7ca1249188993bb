"""Features of the blade airloads at r/R = 0.865 that the UH-60A flight test shows (Li & Chen 2010,
Figs. 2-3, and the UH-60A Airloads Program literature they cite), measured on one trimmed
revolution. No tabulated flight-test airloads are public in the data used here, so the validation
asserts these features instead of point values.

- **C8534** (high speed): the advancing blade's tip region carries negative lift. Feature: the
  minimum of M^2 c_n over the revolution is negative and lies on the advancing side, between
  ``ADVANCING`` = 60 and 150 deg of azimuth (the flight-test minimum is near 90-120 deg).
- **C9017** (high thrust): two dynamic-stall cycles on the retreating side. Feature: the pitching
  moment M^2 c_m has at least two separate sharp nose-down drops (moment stalls) between 180 and 360
  deg, each a local minimum with a prominence of at least ``STALL_PROMINENCE`` = 15 % of the
  revolution's M^2 c_m peak-to-peak, at least 30 deg apart; and the lift responds: before each
  moment stall, within 45 deg, M^2 c_n has a local maximum (the lift overshoot of the stall) from
  which it falls.
"""
from __future__ import annotations

import numpy as np

ADVANCING = (60.0, 150.0)
RETREATING = (180.0, 360.0)
STALL_PROMINENCE = 0.15
STALL_SEPARATION_DEG = 30.0


def _periodic(psi_deg, values):
    psi = np.mod(np.asarray(psi_deg, dtype=float), 360.0)
    order = np.argsort(psi)
    return psi[order], np.asarray(values, dtype=float)[order]


def advancing_side_negative_lift(psi_deg, m2cn) -> dict:
    psi, cn = _periodic(psi_deg, m2cn)
    k = int(np.argmin(cn))
    return {"min_M2Cn": float(cn[k]), "psi_of_min_deg": float(psi[k]),
            "negative": bool(cn[k] < 0.0), "on_advancing_side": bool(ADVANCING[0] <= psi[k] <= ADVANCING[1])}


def moment_stall_cycles(psi_deg, m2cm, m2cn) -> dict:
    """Moment-stall events on the retreating side and the lift overshoot before each (module docstring)."""
    from scipy.signal import find_peaks

    psi, cm = _periodic(psi_deg, m2cm)
    _, cn = _periodic(psi_deg, m2cn)
    step = float(np.median(np.diff(psi)))
    # three revolutions end to end so that peaks near 0/360 deg are found with their neighbours
    cm3, cn3 = np.tile(cm, 3), np.tile(cn, 3)
    n = psi.size
    prominence = STALL_PROMINENCE * float(np.ptp(cm))
    minima, props = find_peaks(-cm3, prominence=prominence, distance=max(int(STALL_SEPARATION_DEG / step), 1))
    events = []
    for k, prom in zip(minima, props["prominences"]):
        if not n <= k < 2 * n:
            continue
        angle = psi[k - n]
        if not RETREATING[0] <= angle <= RETREATING[1]:
            continue
        lo = k - int(round(45.0 / step))
        window = cn3[lo:k + 1]
        j = int(np.argmax(window))
        overshoot = 0 < j < window.size - 1 and window[j] > window[-1]
        events.append({"psi_deg": float(angle), "drop_M2Cm": float(prom), "lift_peak_psi_deg": float(psi[(lo + j) % n]),
                       "lift_falls_after_peak": bool(overshoot)})
    return {"events": events, "count": len(events),
            "two_cycles": bool(len(events) >= 2 and sum(e["lift_falls_after_peak"] for e in events) >= 2),
            "prominence_threshold": prominence}
