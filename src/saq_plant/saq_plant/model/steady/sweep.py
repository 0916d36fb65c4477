"""Transmissibility sweeps (Figs. 3.1-3.27): frequency grids, the carried start, probe
starts, and the ``Transmissibility`` data object."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
import numpy as np
from saq_plant.model.engine import QuarterCarSystem
from saq_plant.model.params import QuarterCarParams
from saq_plant.model.steady.results import SteadyState
from saq_plant.model.steady.starts import probe_states
from saq_plant.model.steady.shooting import distinct_orbits, steady_state

__all__ = ["sweep", "Transmissibility", "log_omegas", "SWEEP_STARTS", "sweep_order", "sweep_iter", "carried_start", "with_probes"]


def log_omegas(start: float, stop: float, n: int) -> np.ndarray:
    """``n`` frequencies log-spaced from ``start`` to ``stop`` (rad/s)."""
    if not (math.isfinite(start) and start > 0):
        raise ValueError(f"omega: start must be > 0 (got {start!r})")
    if not (math.isfinite(stop) and stop > 0):
        raise ValueError(f"omega: stop must be > 0 (got {stop!r})")
    if n < 1:
        raise ValueError(f"omega: N must be >= 1 (got {n!r})")
    if n == 1:
        return np.array([float(start)])
    return np.geomspace(start, stop, n)


@dataclass(frozen=True)
class Transmissibility:
    """A transmissibility sweep (§3.2): one row per frequency.

    ``period_multiple``: m of each converged row (0 where not converged: no number);
    ``orbits``: the distinct stable orbits found at the frequency (1 without ``--probe``
    where converged, 0 where not).  Both default to those values from ``status``.
    """

    omega_rad_s: np.ndarray
    T_acc: np.ndarray
    T_susp: np.ndarray
    T_tire: np.ndarray
    status: tuple[str, ...]
    periods: np.ndarray
    label: str = ""
    results: tuple[SteadyState, ...] = field(default=(), repr=False)
    period_multiple: np.ndarray | None = None
    orbits: np.ndarray | None = None

    CSV_HEADER = "omega_rad_s,T_acc,T_susp,T_tire,status,periods,period_multiple,orbits"
    #: The six-column header before issue 14; such CSVs still read (every converged row
    #: then has period_multiple 1 and orbits 1).
    OLD_CSV_HEADER = "omega_rad_s,T_acc,T_susp,T_tire,status,periods"

    def __post_init__(self) -> None:
        conv = np.array([st == "converged" for st in self.status], dtype=int)
        for name in ("period_multiple", "orbits"):
            v = getattr(self, name)
            object.__setattr__(self, name, conv.copy() if v is None else np.asarray(v, dtype=int))

    def to_csv(self) -> str:
        assert self.period_multiple is not None and self.orbits is not None
        lines = [self.CSV_HEADER]
        for row in zip(self.omega_rad_s, self.T_acc, self.T_susp, self.T_tire, self.status, self.periods,
                       self.period_multiple, self.orbits):
            lines.append(self.csv_row(*row))
        return "\n".join(lines) + "\n"

    @staticmethod
    def csv_row(omega_rad_s: float, T_acc: float, T_susp: float, T_tire: float, status: str, periods: int,
                period_multiple: int = 1, orbits: int = 1) -> str:
        """One CSV line (no newline) of ``to_csv``: the one home of the row format, also
        used by ``saq sweep`` to append each row as soon as its frequency is done.  A row
        that did not converge has empty T and period_multiple fields."""
        def fmt(v: float) -> str:
            return "" if not math.isfinite(v) else repr(float(v))

        m = str(int(period_multiple)) if status == "converged" and period_multiple > 0 else ""
        return (f"{float(omega_rad_s)!r},{fmt(T_acc)},{fmt(T_susp)},{fmt(T_tire)},{status},{int(periods)},"
                f"{m},{int(orbits)}")

    @classmethod
    def result_row(cls, r: SteadyState) -> str:
        """``csv_row`` of one ``SteadyState``."""
        return cls.csv_row(r.omega_rad_s, r.T_acc, r.T_susp, r.T_tire, r.status, r.periods,
                           r.period_multiple, r.n_orbits)

    @classmethod
    def from_results(cls, results: Iterable[SteadyState], label: str = "") -> "Transmissibility":
        rs = tuple(results)
        return cls(
            omega_rad_s=np.array([r.omega_rad_s for r in rs]),
            T_acc=np.array([r.T_acc for r in rs]),
            T_susp=np.array([r.T_susp for r in rs]),
            T_tire=np.array([r.T_tire for r in rs]),
            status=tuple(r.status for r in rs),
            periods=np.array([r.periods for r in rs], dtype=int),
            label=label,
            results=rs,
            period_multiple=np.array([r.period_multiple if r.converged else 0 for r in rs], dtype=int),
            orbits=np.array([r.n_orbits for r in rs], dtype=int),
        )

    @classmethod
    def from_csv(cls, text: str, label: str = "") -> "Transmissibility":
        """Read ``to_csv``'s format, or the six-column one of before (``OLD_CSV_HEADER``)."""
        lines = [ln for ln in text.strip().splitlines() if ln.strip()]
        header = lines[0].strip() if lines else ""
        if header not in (cls.CSV_HEADER, cls.OLD_CSV_HEADER):
            raise ValueError(f"not a transmissibility CSV (expected header {cls.CSV_HEADER!r}, "
                             f"or the older {cls.OLD_CSV_HEADER!r})")
        width = header.count(",") + 1
        cols: list[list[str]] = [ln.split(",") for ln in lines[1:]]
        for i, c in enumerate(cols, start=2):
            if len(c) != width:
                raise ValueError(f"transmissibility CSV line {i}: {len(c)} fields, expected {width}")

        def num(v: str) -> float:
            return float(v) if v else math.nan

        new = width == 8
        return cls(
            omega_rad_s=np.array([float(c[0]) for c in cols]),
            T_acc=np.array([num(c[1]) for c in cols]),
            T_susp=np.array([num(c[2]) for c in cols]),
            T_tire=np.array([num(c[3]) for c in cols]),
            status=tuple(c[4] for c in cols),
            periods=np.array([int(c[5]) for c in cols], dtype=int),
            label=label,
            period_multiple=np.array([int(c[6]) if c[6] else 0 for c in cols], dtype=int) if new else None,
            orbits=np.array([int(c[7]) for c in cols], dtype=int) if new else None,
        )


#: ``saq sweep --start``: every frequency from rest, or a stepped sine (ascending /
#: descending) in which each frequency starts from the previous one's final state.
SWEEP_STARTS = ("rest", "up", "down")


def sweep_order(omegas_rad_s: Sequence[float], start: str) -> list[float]:
    """The order a sweep solves its frequencies in: ascending for ``up``, descending for
    ``down``, as given for ``rest``."""
    if start not in SWEEP_STARTS:
        raise ValueError(f"start: must be one of {', '.join(SWEEP_STARTS)} (got {start!r})")
    ws = [float(w) for w in omegas_rad_s]
    return sorted(ws) if start == "up" else sorted(ws, reverse=True) if start == "down" else ws


def carried_start(previous: SteadyState | None) -> str | tuple[float, ...]:
    """Where a stepped-sine frequency starts: the previous frequency's final state (a rig
    that keeps shaking while the frequency steps; the excitation's phase restarts at 0,
    where x3 = 0 is continuous), or rest for the first frequency and after a frequency
    that diverged or chattered (its state is not a meaningful start)."""
    if previous is None or not previous.final_state or previous.status in ("diverged", "chattering"):
        return "rest"
    return previous.final_state


def with_probes(params: QuarterCarParams, law: object, result: SteadyState, n: int, *,
                label: str = "rest", **kwargs: object) -> SteadyState:
    """``result`` (found from the start named ``label``) with ``orbits``: the distinct
    stable orbits that it and ``n`` more starts (:func:`probe_states`, "probe k") reach
    at its frequency; ``result`` itself when n = 0."""
    if n < 0:
        raise ValueError(f"probe: must be >= 0 (got {n!r})")
    if n == 0:
        return result
    spp = kwargs.get("steps_per_period")
    system = QuarterCarSystem(params, law, result.omega_rad_s, result.amplitude_m, steps_per_period=spp)  # type: ignore[arg-type]
    found = [(label, result)]
    for k, y in enumerate(probe_states(system, n), start=1):
        found.append((f"probe {k}", steady_state(params, law, result.omega_rad_s, result.amplitude_m,
                                                 start=y[:4], **kwargs)))  # type: ignore[arg-type]
    return dataclasses.replace(result, orbits=distinct_orbits(found))


def sweep_iter(
    params: QuarterCarParams,
    law: object,
    omegas_rad_s: Sequence[float],
    amplitude_m: float,
    *,
    start: str = "rest",
    probe: int = 0,
    previous: SteadyState | None = None,
    **kwargs: object,
) -> Iterator[SteadyState]:
    """Steady state at every frequency of ``omegas_rad_s`` in ``sweep_order``, each as
    soon as it is known.  ``start="up"|"down"``: a stepped sine (each frequency starts
    from ``carried_start`` of the one before; ``previous``: the result before the first
    one, for a resumed sweep).  ``probe``: ``with_probes``."""
    order = sweep_order(omegas_rad_s, start)
    for w in order:
        frm = "rest" if start == "rest" else carried_start(previous)
        r = steady_state(params, law, w, amplitude_m, start=frm, **kwargs)  # type: ignore[arg-type]
        r = with_probes(params, law, r, probe, label=start, **kwargs)
        previous = r
        yield r


def sweep(
    params: QuarterCarParams,
    law: object,
    omegas_rad_s: Sequence[float],
    amplitude_m: float,
    *,
    label: str = "",
    **kwargs: object,
) -> Transmissibility:
    """Steady state at every frequency of ``omegas_rad_s`` (``sweep_iter``'s options)."""
    return Transmissibility.from_results(sweep_iter(params, law, omegas_rad_s, amplitude_m, **kwargs), label=label)
