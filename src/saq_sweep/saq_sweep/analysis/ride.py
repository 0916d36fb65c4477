"""Ride metrics on a road: ISO 2631-1 comfort, working space, road holding.

Compute (:func:`ride_metrics`) -> a :class:`RideMetrics` with units in its names ->
CSV rows (:data:`METRICS_HEADER`).  The metrics, each from the standard it comes from:

* ISO 2631-1 (1997) frequency weighting Wk (vertical, seated; Annex A):
  Wk = Hh Hl Ht Hs with the band-limiting high- and low-pass (0.4 Hz, 100 Hz, Q = 1/sqrt 2),
  the acceleration-velocity transition (12.5 Hz, Q4 = 0.63) and the upward step
  (2.37 Hz / 3.35 Hz, Q = 0.91) -- :func:`wk_response`.  It is applied in the frequency
  domain (FFT of the zero-padded record times Wk(j 2 pi f), inverse FFT): the exact
  analogue response, no bilinear-transform warping at the record's sample rate.
* weighted RMS a_w; crest factor max|a_w| / a_w; VDV = (integral a_w^4 dt)^(1/4)
  (m/s^1.75); MTVV = the largest running RMS with a 1 s integration time (§6.3.3,
  linear integration) -- when the record is shorter than 1 s, its whole RMS;
* unweighted RMS x1'';
* working space: RMS and maximum |x1 - x2| about the static position;
* road holding: the dynamic tire force K2 (x3 - x2) about the static load
  (m1 + m2) g: its RMS, that over the static load, and the share of the time it
  unloads the tire completely (x2 - x3 >= (m1 + m2) g / K2 -- the tire would lift off;
  the linear tire of Eq. 2.8 does not, so the number says how often the model leaves
  its validity).

:func:`passive_closed_form` is the independent reference for a passive car on an ISO
8608 road: RMS = sqrt(integral |H(j 2 pi f)|^2 G(f) df) over the road's band, with
G(f) = G_d(f / V) / V the temporal PSD (ISO 8608) and H the transfer function of the
linear car of Eqs. 2.7-2.8 from x3 to x1'', z and the tire deflection.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["G_M_S2", "wk_response", "wk_weight", "RideMetrics", "ride_metrics", "METRICS_HEADER", "RIDE_COLUMNS",
           "metrics_row",
           "wk_state_space", "passive_closed_form", "passive_acc_psd", "passive_transmissibility", "ClosedForm", "PSD_SEGMENT_S"]

#: Welch segment length of the x1'' PSD plots (s): 0.05 Hz resolution.
PSD_SEGMENT_S = 20.0

G_M_S2 = 9.80665  # standard gravity (static tire load)

#: ISO 2631-1 Annex A, Wk (vertical): corner frequencies (Hz) and quality factors.
_WK = {"f1": 0.4, "f2": 100.0, "q1": 1.0 / math.sqrt(2.0), "f3": 12.5, "f4": 12.5, "q4": 0.63,
       "f5": 2.37, "q5": 0.91, "f6": 3.35, "q6": 0.91}

#: The columns of a ``metrics.csv`` row before the metrics (``RideMetrics``' fields) and ``status``.
RIDE_COLUMNS = ("law", "road", "speed_m_s", "length_m", "seed")


def wk_response(f_hz: np.ndarray | float) -> np.ndarray:
    """Wk(j 2 pi f), complex (ISO 2631-1 Annex A)."""
    s = 2j * math.pi * np.asarray(f_hz, dtype=float)
    w = {k: 2.0 * math.pi * v for k, v in _WK.items() if k.startswith("f")}
    q1, q4, q5, q6 = _WK["q1"], _WK["q4"], _WK["q5"], _WK["q6"]
    hh = s**2 / (s**2 + w["f1"] * s / q1 + w["f1"] ** 2)
    hl = w["f2"] ** 2 / (s**2 + w["f2"] * s / q1 + w["f2"] ** 2)
    ht = (1.0 + s / w["f3"]) / (1.0 + s / (q4 * w["f4"]) + s**2 / w["f4"] ** 2)
    hs = (1.0 + s / (q5 * w["f5"]) + s**2 / w["f5"] ** 2) / (1.0 + s / (q6 * w["f6"]) + s**2 / w["f6"] ** 2) \
        * (w["f5"] / w["f6"]) ** 2
    return hh * hl * ht * hs


def wk_state_space() -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(A, B, C, D) of Wk (ISO 2631-1 Annex A), 8 states: the four sections of
    :func:`wk_response` in series (high-pass, low-pass, transition, upward step), each
    section N(s)/(s^2 + w0 s/Q + w0^2) with states ``x1' = w0 x2``, ``x2' = w0 (-x1 -
    x2/Q + u)`` -- both of the input's size, so that an optimiser sees them on one scale.
    D is 0 (the low-pass makes Wk strictly proper)."""
    w = {k: 2.0 * math.pi * v for k, v in _WK.items() if k.startswith("f")}
    q1, q4, q5, q6 = _WK["q1"], _WK["q4"], _WK["q5"], _WK["q6"]
    # (w0, Q, d, r1, r0): N(s) = d D(s) + r1 s + r0
    sections = ((w["f1"], q1, 1.0, -w["f1"] / q1, -w["f1"] ** 2),
                (w["f2"], q1, 0.0, 0.0, w["f2"] ** 2),
                (w["f4"], q4, 0.0, w["f4"] ** 2 / w["f3"], w["f4"] ** 2),
                (w["f6"], q6, 1.0, w["f5"] / q5 - w["f6"] / q6, w["f5"] ** 2 - w["f6"] ** 2))
    A = np.zeros((0, 0))
    B = np.zeros((0, 1))
    C = np.zeros((1, 0))
    D = 1.0
    for w0, q, d, r1, r0 in sections:
        a = np.array([[0.0, w0], [-w0, -w0 / q]])
        b = np.array([[0.0], [w0]])
        c = np.array([[r0 / w0 ** 2, r1 / w0]])
        n = A.shape[0]  # this section after the ones before: its input is their output C x + D u
        A = np.block([[A, np.zeros((n, 2))], [b @ C, a]])
        B = np.vstack([B, b * D])
        C = np.hstack([d * C, c])
        D = d * D
    return A, B, C, D


def wk_weight(acc_m_s2: np.ndarray, dt_s: float) -> np.ndarray:
    """The Wk-weighted acceleration a_w(t) of a uniformly sampled record."""
    a = np.asarray(acc_m_s2, dtype=float)
    n = a.size
    nfft = 1 << max(1, (2 * n - 1).bit_length())  # zero padding: no wrap-around of the response
    spec = np.fft.rfft(a, nfft)
    f = np.fft.rfftfreq(nfft, dt_s)
    return np.fft.irfft(spec * wk_response(f), nfft)[:n]


@dataclass(frozen=True)
class RideMetrics:
    rms_acc_m_s2: float
    rms_acc_wk_m_s2: float
    vdv_m_s1_75: float
    mtvv_m_s2: float
    crest_factor: float
    rms_susp_m: float
    max_susp_m: float
    rms_tire_force_N: float
    tire_force_ratio: float
    liftoff_fraction: float

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in self.__dataclass_fields__}


#: ``metrics.csv``'s header: the ride, every metric, the status (``metrics_row``).
METRICS_HEADER = ",".join((*RIDE_COLUMNS, *RideMetrics.__dataclass_fields__, "status"))


def metrics_row(law: str, road: str, speed_m_s: float, length_m: float, seed: int | str,
                metrics: RideMetrics | None, status: str) -> str:
    """One ``metrics.csv`` row under ``METRICS_HEADER``: the metrics as ``repr`` of floats,
    or empty cells when the ride has none (``status`` says why, e.g. ``chattering``)."""
    values = ([repr(float(v)) for v in metrics.as_dict().values()] if metrics is not None
              else [""] * len(RideMetrics.__dataclass_fields__))
    return ",".join([law, road, repr(speed_m_s), repr(length_m), str(seed), *values, status])


def ride_metrics(history: Any, params: Any, *, mtvv_window_s: float = 1.0) -> RideMetrics:
    """The metrics of a ``saq_plant.model.road.RideHistory`` (uniform samples)."""
    t = np.asarray(history.t_s)
    dt = float(t[1] - t[0])
    acc = np.asarray(history.x1ddot_m_s2)
    aw = wk_weight(acc, dt)
    rms_aw = float(np.sqrt(np.mean(aw**2)))
    win = max(1, int(round(mtvv_window_s / dt)))
    if win >= aw.size:
        mtvv = rms_aw
    else:
        c = np.concatenate(([0.0], np.cumsum(aw**2)))
        mtvv = float(np.sqrt(np.max(c[win:] - c[:-win]) / win))
    z = np.asarray(history.x1_m) - np.asarray(history.x2_m)
    tire = np.asarray(history.x2_m) - np.asarray(history.x3_m)
    dyn_force = params.k2_N_m * tire  # unloading of the tire (N), dynamic part
    static = (params.m1_kg + params.m2_kg) * G_M_S2
    rms_tire = float(np.sqrt(np.mean(dyn_force**2)))
    return RideMetrics(
        rms_acc_m_s2=float(np.sqrt(np.mean(acc**2))),
        rms_acc_wk_m_s2=rms_aw,
        vdv_m_s1_75=float(np.sum(aw**4) * dt) ** 0.25,
        mtvv_m_s2=mtvv,
        crest_factor=float(np.max(np.abs(aw)) / rms_aw) if rms_aw > 0 else math.nan,
        rms_susp_m=float(np.sqrt(np.mean(z**2))),
        max_susp_m=float(np.max(np.abs(z))),
        rms_tire_force_N=rms_tire,
        tire_force_ratio=rms_tire / static,
        liftoff_fraction=float(np.mean(dyn_force >= static)),
    )


@dataclass(frozen=True)
class ClosedForm:
    """RMS values of the passive car's stationary response (Wk included)."""

    rms_acc_m_s2: float
    rms_acc_wk_m_s2: float
    rms_susp_m: float
    rms_tire_m: float


def _passive_h(params: Any, c_Ns_m: float, f_hz: np.ndarray) -> Mapping[str, np.ndarray]:
    m1, m2, k1, k2 = params.m1_kg, params.m2_kg, params.k1_N_m, params.k2_N_m
    A = np.array([[0, 1, 0, 0], [-k1 / m1, -c_Ns_m / m1, k1 / m1, c_Ns_m / m1], [0, 0, 0, 1],
                  [k1 / m2, c_Ns_m / m2, -(k1 + k2) / m2, -c_Ns_m / m2]], dtype=float)
    B = np.array([0.0, 0.0, 0.0, k2 / m2])
    w = 2.0 * math.pi * np.asarray(f_hz)
    X = np.linalg.solve(1j * w[:, None, None] * np.eye(4)[None] - A[None], np.broadcast_to(B, (w.size, 4))[..., None])
    X = X[..., 0]
    return {"acc": X @ A[1], "susp": X[:, 0] - X[:, 2], "tire": X[:, 2] - 1.0}


def passive_closed_form(params: Any, c_Ns_m: float, profile: Any, speed_m_s: float, *, n_points: int = 20001
                        ) -> ClosedForm:
    """sqrt(integral |H|^2 G(f) df) over the profile's band at ``speed_m_s`` (module docstring)."""
    lo, hi = profile.n_band_cycles_m
    f = np.geomspace(lo * speed_m_s, hi * speed_m_s, n_points)
    g = profile.psd_d(f / speed_m_s) / speed_m_s
    h = _passive_h(params, c_Ns_m, f)
    wk = np.abs(wk_response(f)) ** 2

    def rms(power: np.ndarray) -> float:
        return float(math.sqrt(np.trapezoid(power * g, f) if hasattr(np, "trapezoid") else np.trapz(power * g, f)))

    return ClosedForm(rms(np.abs(h["acc"]) ** 2), rms(wk * np.abs(h["acc"]) ** 2), rms(np.abs(h["susp"]) ** 2),
                      rms(np.abs(h["tire"]) ** 2))


def passive_transmissibility(params: Any, c_Ns_m: float, omega_rad_s: np.ndarray) -> np.ndarray:
    """(n, 3): T_acc, T_susp, T_tire (§3.2, ratios to the input velocity A w) of the
    passive linear car at each frequency, in closed form: the steady response to
    x3 = A sin wt is sinusoidal, so each maximum is A |H(j w)| and T = |H(j w)| / w for
    H from x3 to x1'', z and x2 - x3 (the transfer functions of :func:`passive_closed_form`)."""
    w = np.asarray(omega_rad_s, dtype=float)
    h = _passive_h(params, c_Ns_m, w / (2.0 * math.pi))
    return np.stack([np.abs(h["acc"]), np.abs(h["susp"]), np.abs(h["tire"])], axis=1) / w[:, None]


def passive_acc_psd(params: Any, c_Ns_m: float, profile: Any, speed_m_s: float, n_points: int = 2000
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(f, |H_acc(j 2 pi f)|^2 G(f)): the passive car's x1'' PSD on the road's band."""
    lo, hi = profile.n_band_cycles_m
    f = np.geomspace(lo * speed_m_s, hi * speed_m_s, n_points)
    g = profile.psd_d(f / speed_m_s) / speed_m_s
    return f, np.abs(_passive_h(params, c_Ns_m, f)["acc"]) ** 2 * g
