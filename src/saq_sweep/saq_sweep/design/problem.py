"""What a design search evaluates: the gain space, the objectives, the constraints, and
one design's evaluation.

A design is a point in the space of a law's gains (the registry's names,
``saq_controller.laws.registry``).  Its *metrics* come from two kinds of work:

* **sweep metrics** -- the peak of a transmissibility (Eqs. 3.10-3.12's T_acc, T_susp,
  T_tire) over the stated frequency band, from the ideal engine's steady states
  (``saq_plant.model.steady``): ``acc_peak``, ``susp_peak``, ``tire_peak``.  A design
  with a frequency of the band that did not converge gets no number (its status says
  which frequency and why): the peak over a band is not known when part of it is not.
* **road metrics** -- ``NAME@ROAD:SPEED``, e.g. ``acc_wk_rms@iso8608:C:20``: the ISO
  2631-1 / ride metrics of ``saq_sweep.analysis.ride`` on a road of
  ``saq_plant.model.road`` (ISO 8608 class, or a bump / pothole / step) at SPEED m/s,
  ridden for the problem's road duration with its road seed (the same profile for
  every design).

Objectives are minimised.  A constraint ``METRIC<VALUE`` (or ``<=``, ``>``, ``>=``)
excludes the designs that break it from the Pareto set (``status`` ``infeasible``;
their numbers are still reported, they converged).

Plain Python, no ROS, no Dask: ``saq_sweep.design.execute`` ships
:func:`evaluate_chunk` and a :class:`DesignProblem` to wherever the work runs.
"""

from __future__ import annotations

import math
import operator
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any
from saq_plant.shared.errors import SaqError

__all__ = ["DesignError", "GainAxis", "DesignSpace", "Metric", "Constraint", "DesignProblem", "DesignRow",
           "SWEEP_METRICS", "ROAD_METRICS", "DESIGN_STATUSES", "parse_grid", "parse_sample", "parse_metric",
           "parse_constraint", "parse_gains", "evaluate", "evaluate_chunk"]


class DesignError(SaqError):
    """A bad design specification; the message starts with the parameter it names."""


#: sweep metric -> the SteadyState transmissibility whose peak over the band it is
SWEEP_METRICS: Mapping[str, str] = {"acc_peak": "T_acc", "susp_peak": "T_susp", "tire_peak": "T_tire"}

#: road metric -> the ``RideMetrics`` field (``saq_sweep.analysis.ride``; unit in the name)
ROAD_METRICS: Mapping[str, str] = {
    "acc_rms": "rms_acc_m_s2",
    "acc_wk_rms": "rms_acc_wk_m_s2",  # ISO 2631-1 Wk-weighted RMS
    "vdv": "vdv_m_s1_75",  # ISO 2631-1 vibration dose value
    "mtvv": "mtvv_m_s2",  # ISO 2631-1 maximum transient vibration value (1 s)
    "crest": "crest_factor",
    "susp_rms": "rms_susp_m",
    "susp_max": "max_susp_m",  # working space
    "tire_force_rms": "rms_tire_force_N",
    "tire_force_ratio": "tire_force_ratio",  # road holding: RMS dynamic / static load
    "liftoff": "liftoff_fraction",
}

_SWEEP_UNITS = {"T_acc": "1/s", "T_susp": "s", "T_tire": "s"}
_ROAD_UNITS = {"rms_acc_m_s2": "m/s²", "rms_acc_wk_m_s2": "m/s²", "vdv_m_s1_75": "m/s^1.75", "mtvv_m_s2": "m/s²",
               "rms_susp_m": "m", "max_susp_m": "m", "rms_tire_force_N": "N"}

#: ``designs.csv``'s ``status``: ``ok`` (every metric known, every constraint met),
#: ``infeasible`` (known, a constraint broken), or the ideal engine's verdict that
#: withheld the numbers (``not_converged``, ``diverged``, ``chattering``) or ``error``
#: (the law could not be built for these gains, e.g. an LQR design without a solution).
DESIGN_STATUSES = ("ok", "infeasible", "not_converged", "diverged", "chattering", "error")

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def _number(text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise DesignError(f"{what}: not a number: {text!r}") from None
    if not math.isfinite(v):
        raise DesignError(f"{what}: must be finite (got {text!r})")
    return v


# ----------------------------------------------------------------------------- gain space


@dataclass(frozen=True)
class GainAxis:
    """One varied gain: its values (a grid) or its range (a sample); ``log``: spaced
    evenly in log(value) rather than in value."""

    name: str
    low: float
    high: float
    n: int = 0  # grid points (0: a sampled axis)
    log: bool = False

    def grid(self) -> list[float]:
        """The grid values: ``numpy.linspace`` or ``numpy.geomspace`` of low..high."""
        import numpy as np

        if self.n == 1:
            return [float(self.low)]
        spaced = np.geomspace if self.log else np.linspace
        return [float(v) for v in spaced(self.low, self.high, self.n)]

    def scale(self, u: Any) -> Any:
        """Unit-interval samples ``u`` mapped onto low..high (linearly, or in log)."""
        import numpy as np

        if self.log:
            return np.exp(np.log(self.low) + u * (np.log(self.high) - np.log(self.low)))
        return self.low + u * (self.high - self.low)

    def record(self) -> dict[str, Any]:
        return {"gain": self.name, "low": self.low, "high": self.high, **({"n": self.n} if self.n else {}),
                "spacing": "log" if self.log else "linear"}


def _axis(text: str, flag: str, *, grid: bool) -> GainAxis:
    form = "GAIN=START:STOP:N[:log]" if grid else "GAIN=LO:HI[:log]"
    name, sep, rest = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise DesignError(f"{flag}: expected {form}, got {text!r}")
    parts = rest.split(":")
    log = bool(parts) and parts[-1].strip().lower() == "log"
    if log:
        parts = parts[:-1]
    if len(parts) != (3 if grid else 2):
        raise DesignError(f"{flag}: expected {form}, got {text!r}")
    low = _number(parts[0], f"{flag} {name}")
    high = _number(parts[1], f"{flag} {name}")
    n = 0
    if grid:
        try:
            n = int(parts[2])
        except ValueError:
            raise DesignError(f"{flag} {name}: N must be a whole number (got {parts[2]!r})") from None
        if n < 1:
            raise DesignError(f"{flag} {name}: empty grid (N = {n}; need N >= 1)")
    if high < low:
        raise DesignError(f"{flag} {name}: STOP {high:g} is below START {low:g}")
    if log and low <= 0.0:
        raise DesignError(f"{flag} {name}: a log grid needs START > 0 (got {low:g})")
    return GainAxis(name, low, high, n, log)


def parse_grid(text: str, flag: str = "--grid") -> GainAxis:
    """``GAIN=START:STOP:N`` (N values, linear) or ``GAIN=START:STOP:N:log`` (geometric)."""
    return _axis(text, flag, grid=True)


def parse_sample(text: str) -> GainAxis:
    """``GAIN=LO:HI`` or ``GAIN=LO:HI:log``: a range of a Latin-hypercube sample."""
    return _axis(text, "--sample", grid=False)


def parse_gains(text: str, flag: str) -> dict[str, float]:
    """``GAIN=V[,GAIN=V...]`` (a marked design)."""
    out: dict[str, float] = {}
    for part in text.split(","):
        name, sep, value = part.partition("=")
        if not sep or not name.strip():
            raise DesignError(f"{flag}: expected GAIN=V[,GAIN=V...], got {text!r}")
        out[name.strip()] = _number(value, f"{flag} {name.strip()}")
    return out


@dataclass(frozen=True)
class DesignSpace:
    """The varied gains and how the designs are laid out in them: a full factorial grid
    (``itertools.product`` order, the first axis slowest) or a seeded Latin-hypercube
    sample of ``n`` designs (``scipy.stats.qmc.LatinHypercube``, McKay et al. 1979)."""

    axes: tuple[GainAxis, ...]
    n_sample: int = 0  # > 0: a Latin-hypercube sample of this many designs
    seed: int = 0

    def __post_init__(self) -> None:
        names = [a.name for a in self.axes]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise DesignError(f"--grid/--sample: gain {dup[0]} given twice")
        if not self.axes:
            raise DesignError("--grid/--sample: no gain to vary")

    @property
    def gains(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    @property
    def sampled(self) -> bool:
        return self.n_sample > 0

    def designs(self) -> list[tuple[float, ...]]:
        """Every design's gain values, in design-index order."""
        import itertools

        if not self.sampled:
            return [tuple(v) for v in itertools.product(*(a.grid() for a in self.axes))]
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=len(self.axes), rng=self.seed).random(self.n_sample)
        cols = [a.scale(u[:, k]) for k, a in enumerate(self.axes)]
        return [tuple(float(c[i]) for c in cols) for i in range(self.n_sample)]

    def record(self) -> dict[str, Any]:
        out: dict[str, Any] = {"axes": [a.record() for a in self.axes]}
        if self.sampled:
            out.update(kind="latin-hypercube (scipy.stats.qmc.LatinHypercube)", n=self.n_sample, seed=self.seed)
        else:
            out["kind"] = "grid (full factorial, the first --grid slowest)"
        return out


# ----------------------------------------------------------------------------- metrics


@dataclass(frozen=True)
class Metric:
    """A metric as named on the command line (``text``): a sweep peak, or a road metric
    on ``road`` (a ``parse_road`` spec) at ``speed_m_s``."""

    text: str
    name: str
    road: str = ""
    speed_m_s: float = 0.0

    @property
    def is_road(self) -> bool:
        return bool(self.road)

    @property
    def road_case(self) -> tuple[str, float]:
        return (self.road, self.speed_m_s)

    @property
    def label(self) -> str:
        """An axis label: the name as given, what it is, its unit."""
        if not self.is_road:
            t = SWEEP_METRICS[self.name]
            return f"{self.text}: max {t} over the band [{_SWEEP_UNITS[t]}]"
        field_name = ROAD_METRICS[self.name]
        return f"{self.text} [{_ROAD_UNITS.get(field_name, '1')}]"


def parse_metric(text: str, flag: str = "--objectives") -> Metric:
    """``acc_peak`` | ``susp_peak`` | ``tire_peak`` | ``NAME@ROAD:SPEED`` (module docstring)."""
    from saq_plant.model.road import RoadError, parse_road

    text = text.strip()
    name, at, where = text.partition("@")
    if not at:
        if name in SWEEP_METRICS:
            return Metric(text, name)
        if name in ROAD_METRICS:
            raise DesignError(f"{flag}: {name} is a road metric: name its road and speed, e.g. "
                              f"{name}@iso8608:C:20")
        raise DesignError(f"{flag}: unknown objective {name!r} (sweep: {', '.join(SWEEP_METRICS)}; road, as "
                          f"NAME@ROAD:SPEED: {', '.join(ROAD_METRICS)})")
    if name not in ROAD_METRICS:
        raise DesignError(f"{flag}: unknown road metric {name!r} in {text!r} (choose from {', '.join(ROAD_METRICS)})")
    road, colon, speed = where.rpartition(":")
    if not colon or not road:
        raise DesignError(f"{flag}: expected NAME@ROAD:SPEED (e.g. {name}@iso8608:C:20), got {text!r}")
    try:
        spec = parse_road(road)
    except RoadError as exc:
        raise DesignError(f"{flag}: {text}: {exc}") from None
    v = _number(speed, f"{flag} {text}: speed")
    if v <= 0.0:
        raise DesignError(f"{flag}: {text}: speed must be > 0 m/s (got {speed})")
    return Metric(text, name, spec.label, v)


_OPS: Mapping[str, Callable[[float, float], bool]] = {"<=": operator.le, ">=": operator.ge, "<": operator.lt,
                                                      ">": operator.gt}


@dataclass(frozen=True)
class Constraint:
    text: str
    metric: Metric
    op: str
    value: float

    def holds(self, v: float) -> bool:
        return _OPS[self.op](v, self.value)


def parse_constraint(text: str) -> Constraint:
    """``METRIC<VALUE`` (also ``<=``, ``>``, ``>=``), e.g. ``susp_max@iso8608:C:20<0.08``."""
    m = re.fullmatch(rf"\s*(.+?)\s*(<=|>=|<|>)\s*({_NUMBER})\s*", text)
    if m is None:
        raise DesignError(f"--constraint: expected METRIC<VALUE (or <=, >, >=), got {text!r}")
    return Constraint(text.strip(), parse_metric(m.group(1), "--constraint"), m.group(2),
                      _number(m.group(3), "--constraint"))


# ----------------------------------------------------------------------------- the problem


@dataclass(frozen=True)
class DesignRow:
    """One evaluated design: ``values`` holds every metric (objectives and constraint
    metrics, by their text) when the numbers are known, nothing otherwise."""

    index: int
    gains: tuple[float, ...]
    values: Mapping[str, float]
    status: str
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"


@dataclass(frozen=True)
class DesignProblem:
    """Everything that decides a design's numbers (and nothing about where it runs)."""

    params: Any  # QuarterCarParams
    law: str
    gain_names: tuple[str, ...]  # the varied gains, in column order
    fixed_gains: tuple[tuple[str, float], ...]
    damper: str
    capacity: float
    objectives: tuple[Metric, ...]
    constraints: tuple[Constraint, ...] = ()
    omegas_rad_s: tuple[float, ...] = ()
    amplitude_m: float = 0.01
    road_duration_s: float = 100.0
    road_seed: int = 0
    metrics: tuple[Metric, ...] = field(init=False)

    def __post_init__(self) -> None:
        seen: dict[str, Metric] = {}
        for m in (*self.objectives, *(c.metric for c in self.constraints)):
            seen.setdefault(m.text, m)
        object.__setattr__(self, "metrics", tuple(seen.values()))
        if len({m.text for m in self.objectives}) != len(self.objectives):
            raise DesignError("--objectives: an objective is named twice")

    @property
    def needs_sweep(self) -> bool:
        return any(not m.is_road for m in self.metrics)

    @property
    def road_cases(self) -> tuple[tuple[str, float], ...]:
        return tuple(dict.fromkeys(m.road_case for m in self.metrics if m.is_road))

    def with_law(self, law: str, gain_names: Sequence[str], fixed: Sequence[tuple[str, float]] = (),
                 damper: str = "", capacity: float = 1.0) -> "DesignProblem":
        """The same metrics for another law (the passive reference)."""
        return DesignProblem(self.params, law, tuple(gain_names), tuple(fixed), damper, capacity, self.objectives,
                             self.constraints, self.omegas_rad_s, self.amplitude_m, self.road_duration_s,
                             self.road_seed)

    def choice(self, gains: Sequence[float]) -> Any:
        """The ``LawChoice`` of one design (validated: ``LawError`` naming the gain)."""
        from saq_controller.laws import LawChoice

        return LawChoice.of(self.law, {**dict(self.fixed_gains), **dict(zip(self.gain_names, gains))},
                            self.damper or None, self.capacity)

    def profiles(self) -> dict[tuple[str, float], Any]:
        """The road profile of every road case (``RoadError`` if one cannot be made)."""
        from saq_plant.model.road import make_profile, parse_road

        return {(road, v): make_profile(parse_road(road), v * self.road_duration_s, self.road_seed)
                for road, v in self.road_cases}

    def record(self) -> dict[str, Any]:
        """``run.yaml``'s ``problem`` (what ``--resume`` compares)."""
        return {
            "law": self.law, "gains": list(self.gain_names), "fixed_gains": dict(self.fixed_gains),
            "damper": self.damper or None, "capacity": self.capacity,
            "objectives": [m.text for m in self.objectives], "constraints": [c.text for c in self.constraints],
            "sweep_band": ({"omega_min_rad_s": min(self.omegas_rad_s), "omega_max_rad_s": max(self.omegas_rad_s),
                            "n": len(self.omegas_rad_s), "spacing": "log", "amplitude_m": self.amplitude_m}
                           if self.needs_sweep else None),
            "roads": ({"duration_s": self.road_duration_s, "seed": self.road_seed,
                       "cases": [{"road": r, "speed_m_s": v} for r, v in self.road_cases]}
                      if self.road_cases else None),
            "params": self.params.as_dict(),
        }


def _judged(problem: DesignProblem, index: int, gains: tuple[float, ...], values: dict[str, float]) -> DesignRow:
    broken = [c.text for c in problem.constraints if not c.holds(values[c.metric.text])]
    if broken:
        return DesignRow(index, gains, values, "infeasible", "breaks " + "; ".join(broken))
    return DesignRow(index, gains, values, "ok")


def evaluate(problem: DesignProblem, index: int, gains: Sequence[float],
             profiles: Mapping[tuple[str, float], Any] | None = None) -> DesignRow:
    """One design's metrics, or the status that withholds them (module docstring)."""
    from saq_controller.laws import LawError
    from saq_plant.model.engine import ChatteringError
    from saq_plant.model.road import ride
    from saq_plant.model.steady import steady_state

    from saq_sweep.analysis.ride import ride_metrics

    gains = tuple(float(g) for g in gains)
    try:
        law = problem.choice(gains).build(problem.params)
    except (LawError, ValueError, ArithmeticError) as exc:  # e.g. an LQR design without a stabilising solution
        return DesignRow(index, gains, {}, "error", f"the law cannot be built: {exc}")
    values: dict[str, float] = {}
    if problem.needs_sweep:
        peak = dict.fromkeys(SWEEP_METRICS.values(), 0.0)
        for w in problem.omegas_rad_s:
            r = steady_state(problem.params, law, float(w), problem.amplitude_m)
            if not r.converged:
                return DesignRow(index, gains, {}, r.status, f"omega {w:.6g} rad/s: {r.reason}")
            for t in peak:
                peak[t] = max(peak[t], float(getattr(r, t)))
        for m in problem.metrics:
            if not m.is_road:
                values[m.text] = peak[SWEEP_METRICS[m.name]]
    if problem.road_cases:
        profiles = problem.profiles() if profiles is None else profiles
        for case in problem.road_cases:
            try:
                ride_m = ride_metrics(ride(problem.params, law, profiles[case], case[1]), problem.params).as_dict()
            except ChatteringError as exc:
                return DesignRow(index, gains, {}, "chattering", f"{case[0]} at {case[1]:g} m/s: {exc}")
            for m in problem.metrics:
                if m.is_road and m.road_case == case:
                    values[m.text] = float(ride_m[ROAD_METRICS[m.name]])
    return _judged(problem, index, gains, values)


def evaluate_chunk(problem: DesignProblem, items: Sequence[tuple[int, tuple[float, ...]]]) -> list[DesignRow]:
    """Designs ``(index, gains)`` of one work unit, the road profiles made once for all."""
    profiles = problem.profiles() if problem.road_cases else {}
    return [evaluate(problem, i, g, profiles) for i, g in items]
