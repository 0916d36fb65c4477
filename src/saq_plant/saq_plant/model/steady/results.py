"""What a steady-state computation returns: statuses, ``SteadyState``, ``Orbit`` and
the time history of the settled period."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
import numpy as np
from saq_plant.model.engine import S, V1, X1, X2, QuarterCarSystem, Segment

__all__ = ["STATUSES", "SteadyState", "TimeHistory", "Orbit"]

STATUSES = ("converged", "not_converged", "diverged", "chattering")
#: Excitation periods a frequency gets before it is ``not_converged`` (ideal engine;
#: the graph's windows default to the same, ``saq_sweep.analysis.windows.WindowCriteria``).
DEFAULT_MAX_PERIODS = 400


@dataclass(frozen=True)
class TimeHistory:
    """One steady-state period (Figs. 3.3-3.5); every array has the length of ``t_s``."""

    omega_rad_s: float
    t_s: np.ndarray
    x1_m: np.ndarray
    x2_m: np.ndarray
    x3_m: np.ndarray
    x1dot_m_s: np.ndarray
    x2dot_m_s: np.ndarray
    x1ddot_m_s2: np.ndarray
    z_m: np.ndarray  # x1 - x2
    vr_m_s: np.ndarray  # x1' - x2'
    phi: np.ndarray  # condition function, Table 2.1
    fd_N: np.ndarray  # damper force F_d
    fd_ref_N: np.ndarray  # active reference force F_d* (the law's "on" force)
    rf_N: np.ndarray  # resultant of inertia and spring force on m1: m1 x1'' + K1 (x1 - x2)
    locked: np.ndarray  # bool: the damper holds vr = 0 (lock-up, §2.5)
    friction1_N: np.ndarray  # guide friction on m1, acting against x1' (Eq. 5.3)
    friction2_N: np.ndarray  # guide friction on m2 (Eq. 5.4)
    stuck1: np.ndarray  # bool: m1 sticks to the guide (Eq. 5.2)
    stuck2: np.ndarray  # bool: m2 sticks to the guide


@dataclass(frozen=True)
class SteadyState:
    omega_rad_s: float
    amplitude_m: float
    status: str
    periods: int
    T_acc: float
    T_susp: float
    T_tire: float
    reason: str = ""
    switches_per_period: float = math.nan
    lockup_fraction: float = 0.0
    #: Share of the period an on-off law slides on a switching surface (its Filippov
    #: solution, realisable only by infinitely fast switching; ``sliding_surface``).
    sliding_fraction: float = 0.0
    sliding_surface: str = ""  # e.g. "x1' = 0" (the factor of Phi it slides on)
    peaks: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    #: Fraction of the period in each named stage of a law that names them
    #: (``stage_name``: firm / soft / demand of the clipped-demand laws); None otherwise.
    stage_fractions: Mapping[str, float] | None = None
    history: TimeHistory | None = None
    #: m: the response repeats after m excitation periods (m > 1: a subharmonic of
    #: order m); the maxima above are taken over those m periods.
    period_multiple: int = 1
    #: Largest |Floquet multiplier| of the m-period map at the orbit (< 1: stable); NaN
    #: where not computed (plain integration without Newton shooting, not converged).
    floquet_radius: float = math.nan
    #: ``not_converged`` only: the largest |Floquet multiplier| (>= 1) of the periodic
    #: orbits Newton shooting found and rejected as unstable -- the motion is bounded
    #: but not periodic because the only periodic orbit there repels; NaN if shooting
    #: found none (or the row converged).
    unstable_floquet_radius: float = math.nan
    #: (x1, x1', x2, x2') at the end of the last integrated period: where a stepped-sine
    #: sweep (``--start up|down``) starts the next frequency; () if unknown.
    final_state: tuple[float, ...] = ()
    #: With ``--probe``: every distinct stable orbit found at this frequency.
    orbits: tuple["Orbit", ...] = ()

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    @property
    def n_orbits(self) -> int:
        """Distinct stable orbits found: ``len(orbits)`` after a probe, else 1 if converged."""
        return len(self.orbits) if self.orbits else int(self.converged)


@dataclass(frozen=True)
class Orbit:
    """One distinct stable periodic orbit at a frequency (``--probe``), and the starts
    that found it ("rest", "up", "down", "probe 3", ...)."""

    T_acc: float
    T_susp: float
    T_tire: float
    period_multiple: int
    floquet_radius: float
    found_by: tuple[str, ...]


def history_of_segments(system: QuarterCarSystem, segments: Sequence[Segment], t_offset: float) -> TimeHistory:
    law_ch = system.law_channel
    p = system.params
    rows_t, rows_y, rows_fd, rows_ref, rows_acc, rows_lock = [], [], [], [], [], []
    rows_ff: list[tuple[float, float]] = []
    rows_stuck: list[tuple[bool, bool]] = []
    n_ch = len(system.channels)
    for seg in segments:
        fd_form = seg.mode.forces[0]
        cs = system.channel_signs(seg.mode.key, 0)
        locked = 0 in cs and law_ch.sliding_account == "lock-up"
        ref_signs = tuple(1 if s == 0 else s for s in cs)
        ref_form = law_ch.reference_form(ref_signs)
        stuck = tuple(n_ch > ci and ci in seg.mode.sliding for ci in (1, 2))
        for t, y in zip(seg.times, seg.states):
            rows_t.append(t - t_offset)
            rows_y.append(y)
            rows_fd.append(float(fd_form @ y))
            rows_ref.append(float(ref_form @ y))
            rows_acc.append(float(seg.mode.M[V1] @ y))
            rows_lock.append(locked)
            rows_ff.append(tuple(float(seg.mode.forces[ci] @ y) if n_ch > ci else 0.0 for ci in (1, 2)))  # type: ignore[arg-type]
            rows_stuck.append(stuck)  # type: ignore[arg-type]
    Y = np.array(rows_y)
    t = np.array(rows_t)
    x3 = system.amplitude * Y[:, S]
    z = Y[:, X1] - Y[:, X2]
    vr = Y[:, V1] - Y[:, 3]
    phi = np.array([law_ch.condition_phi(y) for y in Y]) if law_ch.n_factors else np.ones(len(t))
    acc = np.array(rows_acc)
    return TimeHistory(
        omega_rad_s=system.omega,
        t_s=t,
        x1_m=Y[:, X1],
        x2_m=Y[:, X2],
        x3_m=x3,
        x1dot_m_s=Y[:, V1],
        x2dot_m_s=Y[:, 3],
        x1ddot_m_s2=acc,
        z_m=z,
        vr_m_s=vr,
        phi=phi,
        fd_N=np.array(rows_fd),
        fd_ref_N=np.array(rows_ref),
        rf_N=p.m1_kg * acc + p.k1_N_m * z,
        locked=np.array(rows_lock, dtype=bool),
        friction1_N=np.array([f[0] for f in rows_ff]),
        friction2_N=np.array([f[1] for f in rows_ff]),
        stuck1=np.array([s[0] for s in rows_stuck], dtype=bool),
        stuck2=np.array([s[1] for s in rows_stuck], dtype=bool),
    )
