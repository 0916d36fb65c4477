"""Road inputs: ISO 8608 random profiles and discrete events, and the exact ride on them.

Profiles (spatial, elevation z(x) in m on a grid of spacing ``dx_m``):

* **ISO 8608 random roads**, classes A-H: displacement PSD
  G_d(n) = G_d(n0) (n / n0)^-w, n0 = 0.1 cycles/m, w = 2, G_d(n0) the class's geometric
  mean (A 16e-6 m^3, x4 per class).  Generated as a sum of random-phase harmonics
  (Shinozuka & Jan 1972; the method of ISO 8608's Annex and of most road studies),
  z(x) = sum_k sqrt(2 G_d(n_k) dn) cos(2 pi n_k x + phi_k), phi_k uniform in [0, 2 pi)
  from ``numpy.random.default_rng(seed)``, with n_k = k / L spaced by dn = 1 / L over the
  band [n_min, n_max] (default 0.011-2.83 cycles/m, ISO 8608's band).  Why this
  generator: its amplitudes are deterministic, so the profile's mean square over the
  road length L is exactly sum G_d(n_k) dn for *every* seed (the harmonics are
  orthogonal over L), and so is the steady mean square of any linear response -- the
  passive car's RMS values do not scatter with the seed at all (up to the start from
  rest); only a nonlinear (semi-active) response does.  Filtered white noise would
  instead scatter the RMS values by about 1/sqrt(bandwidth x duration).
* **Events** on a flat road: half-sine bump (height, length), pothole (a half-sine dip:
  depth, length), step (height), starting ``lead_m`` into the road.

The ride (``ride``): the car moves at a constant speed V, so the base displacement is
x3(t) = z(V t), piecewise linear in time between the profile's samples.  The ideal
engine integrates that exactly: ``QuarterCarSystem(base_input="ramp")`` holds x3 and
its slope as states, the slope set at each sample; between samples every mode is
linear, events (switching, lock-up) are located exactly as in the harmonic case.  No
fixed-step integrator on this path.  The car starts at rest on the first sample.

Pure numerics: no rclpy, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from saq_plant.model.engine import C, NSTATE, ONE, S, V1, V2, X1, X2, QuarterCarSystem, Simulator, swings_through_zero
from saq_plant.model.params import QuarterCarParams
from saq_plant.shared.errors import SaqError

__all__ = ["ROAD_CLASSES", "N0_CYCLES_M", "WAVINESS", "DEFAULT_N_BAND", "DEFAULT_DX_M", "RoadSpec", "RoadProfile",
           "parse_road", "iso8608_profile", "event_profile", "make_profile", "RideHistory", "ride", "graph_grid"]

#: ISO 8608 geometric-mean G_d(n0) per class (m^3), n0 = 0.1 cycles/m.
ROAD_CLASSES = {c: 16e-6 * 4.0**i for i, c in enumerate("ABCDEFGH")}
N0_CYCLES_M = 0.1
WAVINESS = 2.0
#: The spatial band of the random profiles (cycles/m), written to run.yaml as n_min, n_max.
DEFAULT_N_BAND = (0.011, 2.83)
#: Profile sample spacing: 14 samples on the shortest wavelength (1/2.83 m); linear
#: interpolation keeps 99 % of a harmonic's power there (sinc^2(n dx) = 0.990).
DEFAULT_DX_M = 0.025
EVENT_LEAD_M = 5.0


class RoadError(SaqError):
    """Bad road input; the message starts with the parameter it names."""


@dataclass(frozen=True)
class RoadSpec:
    """What the user asked for: ``iso8608:C``, ``bump:H:L``, ``pothole:D:L``, ``step:H``."""

    kind: str
    road_class: str = ""
    height_m: float = 0.0
    length_m: float = 0.0

    @property
    def label(self) -> str:
        if self.kind == "iso8608":
            return f"iso8608:{self.road_class}"
        if self.kind == "step":
            return f"step:{self.height_m:g}"
        return f"{self.kind}:{self.height_m:g}:{self.length_m:g}"


def _positive(text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise RoadError(f"road: {what} must be a number (got {text!r})") from None
    if not (math.isfinite(v) and v > 0):
        raise RoadError(f"road: {what} must be > 0 (got {text!r})")
    return v


def parse_road(text: str) -> RoadSpec:
    """``iso8608:CLASS`` (A-H), ``bump:H_M:L_M``, ``pothole:D_M:L_M``, ``step:H_M``."""
    parts = text.strip().split(":")
    kind = parts[0].lower()
    if kind == "iso8608":
        if len(parts) != 2 or parts[1].upper() not in ROAD_CLASSES:
            raise RoadError(f"road: iso8608 needs a class A-H, e.g. iso8608:C (got {text!r})")
        return RoadSpec("iso8608", road_class=parts[1].upper())
    if kind in ("bump", "pothole"):
        if len(parts) != 3:
            raise RoadError(f"road: {kind} needs {kind}:{'H' if kind == 'bump' else 'D'}_M:L_M (got {text!r})")
        return RoadSpec(kind, height_m=_positive(parts[1], f"{kind} {'height' if kind == 'bump' else 'depth'}"),
                        length_m=_positive(parts[2], f"{kind} length"))
    if kind == "step":
        if len(parts) != 2:
            raise RoadError(f"road: step needs step:H_M (got {text!r})")
        try:
            h = float(parts[1])
        except ValueError:
            raise RoadError(f"road: step height must be a number (got {parts[1]!r})") from None
        if not math.isfinite(h) or h == 0.0:
            raise RoadError(f"road: step height must be finite and non-zero (got {parts[1]!r})")
        return RoadSpec("step", height_m=h)
    raise RoadError(f"road: unknown road {text!r} (iso8608:CLASS, bump:H:L, pothole:D:L or step:H)")


@dataclass(frozen=True)
class RoadProfile:
    """Elevation ``z_m`` at ``x_m = k dx_m`` (k = 0..n), and how it was made."""

    spec: RoadSpec
    dx_m: float
    z_m: np.ndarray
    seed: int | None = None
    n_band_cycles_m: tuple[float, float] | None = None
    n_harmonics: int = 0

    @property
    def length_m(self) -> float:
        return self.dx_m * (len(self.z_m) - 1)

    @property
    def x_m(self) -> np.ndarray:
        return self.dx_m * np.arange(len(self.z_m))

    def psd_d(self, n_cycles_m: np.ndarray) -> np.ndarray:
        """The ISO 8608 displacement PSD G_d(n) of this class (m^3), zero outside the band."""
        g0 = ROAD_CLASSES[self.spec.road_class]
        n = np.asarray(n_cycles_m, dtype=float)
        lo, hi = self.n_band_cycles_m or DEFAULT_N_BAND
        with np.errstate(divide="ignore"):
            g = g0 * (n / N0_CYCLES_M) ** (-WAVINESS)
        return np.where((n >= lo) & (n <= hi), g, 0.0)


def _grid(length_m: float, dx_m: float) -> int:
    if not (math.isfinite(length_m) and length_m > 0):
        raise RoadError(f"length: must be > 0 m (got {length_m!r})")
    if not (math.isfinite(dx_m) and dx_m > 0):
        raise RoadError(f"dx: must be > 0 m (got {dx_m!r})")
    n = int(round(length_m / dx_m))
    if n < 2:
        raise RoadError(f"length: {length_m:g} m is shorter than two profile samples of {dx_m:g} m")
    return n


def iso8608_profile(road_class: str, length_m: float, seed: int, *, n_band: tuple[float, float] = DEFAULT_N_BAND,
                    dx_m: float = DEFAULT_DX_M) -> RoadProfile:
    """A random-phase ISO 8608 profile (module docstring), reproducible from ``seed``."""
    if road_class not in ROAD_CLASSES:
        raise RoadError(f"road: unknown ISO 8608 class {road_class!r} (A-H)")
    lo, hi = n_band
    if not (0 < lo < hi):
        raise RoadError(f"n_band: must satisfy 0 < n_min < n_max (got {n_band!r})")
    n = _grid(length_m, dx_m)
    length = n * dx_m
    if hi > 0.5 / dx_m:
        raise RoadError(f"dx: {dx_m:g} m cannot represent n_max = {hi:g} cycles/m (needs dx < {0.5 / hi:g} m)")
    k = np.arange(math.ceil(lo * length), math.floor(hi * length) + 1)
    if k.size == 0:
        raise RoadError(f"length: {length_m:g} m holds no harmonic of the band {lo:g}-{hi:g} cycles/m")
    nk = k / length
    dn = 1.0 / length
    g0 = ROAD_CLASSES[road_class]
    amp = np.sqrt(2.0 * g0 * (nk / N0_CYCLES_M) ** (-WAVINESS) * dn)
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, size=nk.size)
    # z_j = sum_k a_k cos(2 pi k j / n + phi_k), j = 0..n-1: harmonics k / L on the grid
    # x_j = j L / n are exactly an inverse real FFT (numpy.fft.irfft; k < n / 2 by the
    # dx check above), the same sum to round-off; the road closes on itself, z_n = z_0.
    spectrum = np.zeros(n // 2 + 1, dtype=complex)
    spectrum[k] = 0.5 * n * amp * np.exp(1j * phase)
    z = np.empty(n + 1)
    z[:n] = np.fft.irfft(spectrum, n)
    z[n] = z[0]
    spec = RoadSpec("iso8608", road_class=road_class)
    return RoadProfile(spec, dx_m, z, seed=int(seed), n_band_cycles_m=(float(lo), float(hi)), n_harmonics=int(nk.size))


def event_profile(spec: RoadSpec, length_m: float, *, dx_m: float = DEFAULT_DX_M,
                  lead_m: float = EVENT_LEAD_M) -> RoadProfile:
    """A flat road with one event ``lead_m`` in: half-sine bump / pothole, or a step."""
    n = _grid(length_m, dx_m)
    x = dx_m * np.arange(n + 1)
    if spec.kind == "step":
        if lead_m >= n * dx_m:
            raise RoadError(f"length: the road ({length_m:g} m) ends before the step at {lead_m:g} m")
        z = np.where(x >= lead_m, spec.height_m, 0.0)
    elif spec.kind in ("bump", "pothole"):
        if lead_m + spec.length_m > n * dx_m:
            raise RoadError(f"road: the {spec.kind} ({spec.length_m:g} m from {lead_m:g} m) is longer than the "
                            f"road ({length_m:g} m)")
        if spec.length_m < 2 * dx_m:
            raise RoadError(f"road: the {spec.kind} length {spec.length_m:g} m is under two profile samples "
                            f"({dx_m:g} m each)")
        sign = 1.0 if spec.kind == "bump" else -1.0
        inside = (x >= lead_m) & (x <= lead_m + spec.length_m)
        z = np.where(inside, sign * spec.height_m * np.sin(math.pi * (x - lead_m) / spec.length_m), 0.0)
    else:
        raise RoadError(f"road: {spec.kind} is not an event")
    return RoadProfile(spec, dx_m, z)


def make_profile(spec: RoadSpec, length_m: float, seed: int = 0, *, dx_m: float = DEFAULT_DX_M,
                 n_band: tuple[float, float] = DEFAULT_N_BAND) -> RoadProfile:
    if spec.kind == "iso8608":
        return iso8608_profile(spec.road_class, length_m, seed, n_band=n_band, dx_m=dx_m)
    return event_profile(spec, length_m, dx_m=dx_m)


def graph_grid(speed_m_s: float, control_period_s: float, dx_m: float | None = None) -> tuple[float, int]:
    """(dx, m): the profile spacing and the control periods per profile sample of a ride
    in the node graph, whose plant steps a fixed control period dt: the base is linear
    between samples (as in :func:`ride`), so a sample interval dx / V must be a whole
    number m >= 1 of control periods.  ``dx_m`` None: the largest m V dt not over
    :data:`DEFAULT_DX_M` (at least V dt); a given ``dx_m`` must be such a multiple."""
    if not (math.isfinite(speed_m_s) and speed_m_s > 0):
        raise RoadError(f"speed: must be > 0 m/s (got {speed_m_s!r})")
    if not (math.isfinite(control_period_s) and control_period_s > 0):
        raise RoadError(f"control_period_s: must be > 0 s (got {control_period_s!r})")
    step_m = speed_m_s * control_period_s  # distance per control period
    if dx_m is None:
        m = max(1, int(math.floor(DEFAULT_DX_M / step_m + 1e-9)))
        return m * step_m, m
    if not (math.isfinite(dx_m) and dx_m > 0):
        raise RoadError(f"dx: must be > 0 m (got {dx_m!r})")
    ratio = dx_m / step_m
    m = int(round(ratio))
    if m < 1 or abs(ratio - m) > 1e-9 * ratio:
        lo = max(1, int(math.floor(ratio)))
        raise RoadError(f"dx: {dx_m:g} m at {speed_m_s:g} m/s is {ratio:.6g} control periods of {control_period_s:g} s; "
                        f"the node graph needs a whole number (e.g. --dx {lo * step_m:.6g}, or leave --dx out)")
    return dx_m, m


@dataclass(frozen=True)
class RideHistory:
    """The ride at every profile sample (time ``t_s = k dx / V``)."""

    speed_m_s: float
    t_s: np.ndarray
    x1_m: np.ndarray
    x2_m: np.ndarray
    x3_m: np.ndarray
    x1dot_m_s: np.ndarray
    x2dot_m_s: np.ndarray
    x1ddot_m_s2: np.ndarray
    fd_N: np.ndarray
    n_events: int

    @property
    def z_m(self) -> np.ndarray:
        return self.x1_m - self.x2_m

    @property
    def vr_m_s(self) -> np.ndarray:
        return self.x1dot_m_s - self.x2dot_m_s

    @property
    def tire_m(self) -> np.ndarray:
        return self.x2_m - self.x3_m


def ride(params: QuarterCarParams, law: Any, profile: RoadProfile, speed_m_s: float) -> RideHistory:
    """The car at ``speed_m_s`` over ``profile``, from rest on its first sample (exact)."""
    if not (math.isfinite(speed_m_s) and speed_m_s > 0):
        raise RoadError(f"speed: must be > 0 m/s (got {speed_m_s!r})")
    dt = profile.dx_m / speed_m_s
    z = np.asarray(profile.z_m, dtype=float)
    slopes = np.diff(z) / dt
    system = QuarterCarSystem(params, law, params.omega2_rad_s, 1.0, step_s=dt, base_input="ramp")
    sim = Simulator(system, "exact", max_events_per_period=200)
    ns = system.n_steps
    n = len(z)
    states = np.empty((n, NSTATE))
    modes: list[Any] = [None] * n  # the mode each sample ends in (x1'' and F_d are one-sided there)
    y = np.zeros(NSTATE)
    y[X1] = y[X2] = y[S] = z[0]
    y[ONE] = 1.0
    y[C] = slopes[0] if len(slopes) else 0.0
    signs = system.initial_signs(y)
    events = 0
    # Per mode: the propagator over one sample interval and, for a mode without sliding,
    # its guards with the signs they must keep -- the engine's grid step and its
    # ``first_violation`` test, without the per-call bookkeeping (most samples cross nothing).
    fast: dict[tuple[int, ...], tuple[np.ndarray, Any, np.ndarray, np.ndarray] | None] = {}
    states[0], modes[0] = y, system.mode(signs)
    for k in range(n - 1):
        y = y.copy()
        y[C] = slopes[k]  # the base's slope over this sample interval
        y[S] = z[k]  # re-anchor x3 on the profile (removes round-off drift)
        if 0 in signs:
            signs = system.release_inconsistent_sliding(signs, y)
        entry = fast.get(signs, False)
        if entry is False:
            mode = system.mode(signs)
            entry = None
            if ns == 1 and not mode.sliding:
                expected = np.array([signs[idx] for _, idx, _ in mode.guard_ids], dtype=float)
                # guards and their rates with the expected signs folded in
                entry = (mode.powers[1], mode, mode.guards * expected[:, None], mode.guard_rates * expected[:, None])
            fast[signs] = entry
        if entry is not None:
            E, mode, GE, RE = entry
            y_end = E @ y
            if not GE.size:  # no switching surface (passive)
                y = y_end
                states[k + 1], modes[k + 1] = y, mode
                continue
            g1 = GE @ y_end
            if not (g1 < 0.0).any():
                d1 = RE @ y_end
                d0 = RE @ y
                # a swing through zero inside the sample interval (Simulator.first_violation)
                if not ((d0 < 0.0) & (d1 > 0.0)).any() or not swings_through_zero(
                        np.vstack([GE @ y, g1]), np.vstack([d0, d1]) * dt)[0]:
                    y = y_end
                    states[k + 1], modes[k + 1] = y, mode
                    continue
        mode = system.mode(signs)
        Ys = mode.powers[:ns + 1] @ y
        if ns < len(mode.powers) and sim.first_violation(mode, signs, Ys) is None:
            y = Ys[-1]
        else:
            res = sim.run_steps(y, signs, record=False, want_jacobian=False)
            y, signs = res.y_end, res.signs_end
            events += res.n_events
        states[k + 1], modes[k + 1] = y, system.mode(signs)
    out = np.empty((n, 2))  # x1'', F_d at each sample, by the mode it ends in
    by_mode: dict[int, list[int]] = {}
    for i, m in enumerate(modes):
        by_mode.setdefault(id(m), []).append(i)
    for idx in by_mode.values():
        m = modes[idx[0]]
        out[idx] = states[idx] @ np.column_stack((m.M[V1], m.forces[0]))
    t = dt * np.arange(n)
    return RideHistory(float(speed_m_s), t, states[:, X1].copy(), states[:, X2].copy(), z.copy(), states[:, V1].copy(),
                       states[:, V2].copy(), out[:, 0].copy(), out[:, 1].copy(), events)
