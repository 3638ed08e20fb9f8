"""The records of a ``tune`` run: a baseline design, each sign region's
best, the interior check and the result (:class:`TuneResult`)."""
import math
from dataclasses import dataclass, field
from typing import Optional


from derive.analysis.design.tune_box import BOX, Objective, corner_count
from derive.analysis.plant.types import Design, Record


@dataclass(frozen=True)
class Baseline(Record):
    """A configured design scored like the tuned one (:func:`baselines`)."""
    name: str
    design: Design
    worst_case_damping_ratio: float
    stable_at_all_corners: bool
    nominal_damping_ratio: float
    stable_nominal: bool
    slowest_time_constant: Optional[float]
    extra: dict = field(default_factory=dict)

    def to_json(self):
        return {"name": self.name, **self.design.as_dict(),
                "worst_case_damping_ratio": self.worst_case_damping_ratio,
                "stable_at_all_corners": self.stable_at_all_corners,
                "nominal_damping_ratio": self.nominal_damping_ratio,
                "stable_nominal": self.stable_nominal,
                "slowest_time_constant": self.slowest_time_constant, **self.extra}


@dataclass(frozen=True)
class RegionResult(Record):
    """The best design of one sign region (:data:`REGIONS`) and its checks;
    ``violation`` (worst ``(Re s + bound)/|s|`` over the corners, not in the
    JSON) ranks regions without a stable design."""
    region: str
    k_sign: int
    knut_sign: int
    design: Design
    worst_case_damping_ratio: float
    nominal_damping_ratio: float
    stable_at_all_corners: bool
    exact_hurwitz_all_corners: bool
    slowest_time_constant: Optional[float]
    evaluations: int
    at_search_bounds: tuple
    violation: float
    score: Optional[float] = None
    extra: dict = field(default_factory=dict)

    @property
    def certified(self):
        """Eigenvalues certified and exact Routh-Hurwitz at every corner."""
        return bool(self.stable_at_all_corners and self.exact_hurwitz_all_corners)

    @property
    def objective_value(self):
        """What the region's search maximised: ``score`` (``--objective
        pointing``: the damping with the orbit pair, or minus the worst-case
        pointing error), else the worst-case damping."""
        return self.worst_case_damping_ratio if self.score is None else self.score

    def rank(self):
        """Certified first, then stable, then by the objective (stable; the
        worst-case damping unless ``score``) or by how little the worst pole
        is right of the axis (unstable)."""
        return (self.certified, self.stable_at_all_corners,
                self.objective_value if self.stable_at_all_corners
                else -self.violation)

    def to_json(self):
        return {"region": self.region, "k_sign": self.k_sign, "knut_sign": self.knut_sign,
                "design": self.design.as_dict(),
                "worst_case_damping_ratio": self.worst_case_damping_ratio,
                "nominal_damping_ratio": self.nominal_damping_ratio,
                "stable_at_all_corners": self.stable_at_all_corners,
                "exact_hurwitz_all_corners": self.exact_hurwitz_all_corners,
                "certified": self.certified, "slowest_time_constant": self.slowest_time_constant,
                "evaluations": self.evaluations, "at_search_bounds": list(self.at_search_bounds),
                **self.extra}


@dataclass(frozen=True)
class InteriorCheck(Record):
    """Worst damping and stability at ``samples`` random points inside the box."""
    samples: int
    worst_case_damping_ratio: float
    all_stable: bool


@dataclass(frozen=True)
class TuneResult(Record):
    """Outcome of :func:`tune`: the reported design (the best region's),
    its checks, every region's best, the configured designs scored alike.
    ``to_json()`` is the object ``tune --json`` prints (a contract);
    ``history`` (per region, the best energy per generation) is not in it."""
    design: Design
    worst_case_damping_ratio: float
    nominal_damping_ratio: float
    stable_at_all_corners: bool
    exact_hurwitz_all_corners: bool
    interior_check: InteriorCheck
    baselines: tuple
    evaluations: int
    seconds: float
    bounds: dict
    tuned_pd: bool
    uncertainty: dict
    history: dict = field(default_factory=dict)
    slowest_time_constant: Optional[float] = None
    at_bounds: tuple = ()
    regions: tuple = ()
    best_region: Optional[str] = None
    corner_evaluations: Optional[int] = None
    bound_sources: dict = field(default_factory=dict)
    sampled_law: dict = None
    general: bool = False
    uncertainty_absolute: dict = field(default_factory=dict)
    box: tuple = BOX
    box_defaults: tuple = ()
    objective: Optional[Objective] = None
    best_extra: dict = field(default_factory=dict)
    units: str = "in-lbf-s"

    @property
    def certified(self):
        """The reported design is stable at every corner, eigenvalues
        certified and exact Routh-Hurwitz (``tune`` exits 1 when not)."""
        return bool(self.stable_at_all_corners and self.exact_hurwitz_all_corners)

    @property
    def pointing(self):
        """True for ``--objective pointing`` (its keys are in the JSON)."""
        return self.objective is not None and self.objective.name != "nutation"

    @property
    def corners(self):
        """How many corners the box has: ``2^len(box)`` (``box``: the names
        that make corners; ``box_defaults``: those at their default width)."""
        return corner_count(self.box)

    @property
    def best_baseline(self):
        """The configured design stable at every corner with the largest
        worst-case damping (None when there is none)."""
        return max((b for b in self.baselines if b.stable_at_all_corners),
                   key=lambda b: b.worst_case_damping_ratio, default=None)

    @property
    def improvement(self):
        """Worst-case damping over that of :attr:`best_baseline` (None when
        there is none or it does not damp)."""
        best = self.best_baseline
        if best is None or best.worst_case_damping_ratio <= 0:
            return None
        return self.worst_case_damping_ratio / best.worst_case_damping_ratio

    def to_json(self):
        best = self.best_baseline
        return {
            **self.design.as_dict(),
            "worst_case_damping_ratio": self.worst_case_damping_ratio,
            "nominal_damping_ratio": self.nominal_damping_ratio,
            "stable_at_all_corners": self.stable_at_all_corners,
            "exact_hurwitz_all_corners": self.exact_hurwitz_all_corners,
            "corners": self.corners,
            "uncertainty": dict(self.uncertainty),
            "interior_check": self.interior_check.to_json(),
            "baselines": [b.to_json() for b in self.baselines],
            "evaluations": self.evaluations,
            "seconds": self.seconds,
            "bounds": {n: list(b) for n, b in self.bounds.items()},
            "tuned_pd": self.tuned_pd,
            "slowest_time_constant": self.slowest_time_constant,
            "at_search_bounds": list(self.at_bounds),
            "regions": [e.to_json() for e in self.regions],
            "best_region": self.best_region,
            "corner_evaluations": self.corner_evaluations,
            "bound_sources": dict(self.bound_sources),
            "sampled_law": self.sampled_law,
            "best_baseline": None if best is None else best.name,
            "improvement_over_best_baseline": self.improvement,
            "certified": self.certified,
            "units": self.units,
            **({"model": "general", "box": list(self.box),
                "uncertainty_absolute": dict(self.uncertainty_absolute)} if self.general else {}),
            **({"objective": self.objective.name, "pointing_metric": self.objective.metric,
                "tilt_loop": self.objective.tilt, **self.best_extra} if self.pointing else {}),
        }

    def as_dict(self):
        """:meth:`to_json` (the name of the earlier API)."""
        return self.to_json()


def _tc(decay):
    """Time constant 1/decay (s); None when not decaying."""
    return float(1.0 / decay) if decay > 0 and math.isfinite(decay) else None
