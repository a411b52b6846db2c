"""Verdicts: is a flown mission ok, and if not, why — in words and numbers.

A run is **ok** when (``[tolerance]``, defaults in :class:`~geoauv.mission.spec.Tolerance`)

* the plan is feasible and the simulation ran to its end;
* the simulated final position is within ``position`` (0.1 m) of the goal and the
  attitude within ``attitude_deg`` (2°);
* no thruster saturates: at no sample do the thrusters, at their limits, fall short of
  the wrench asked of them inside the input span;
* the vehicle stays below the surface (unless ``allow_surface``).

A mission with an ``[expect]`` table (a reproduction of one of the seed's experiments)
is judged against the stated miss instead: it is ok when the flown miss lies in the
expected range — it reproduces the experiment.

Every failed rule becomes a :class:`Cause`; misses are explained by what the plan left
out of the dynamics: the potential wrench the inputs could not give (which axis, peak
N or N·m, impulse N·s) and unstable open-loop stretches (when, how fast an error grows).
:attr:`Verdict.headline` ("OK: …" / "NOT OK: …" and the cause) is what a report, the
demo index and the CLI print first.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..dynamics.equations import parameters_of, restoring_wrench
from ..planning.api import Plan
from ..planning.assessment import PathAssessment, assess_path
from ..vehicle.model import AXIS_NAMES, WRENCH_UNITS
from .flight import SURFACE_ALLOWANCE, Flight
from .spec import Mission

__all__ = ["Cause", "Verdict", "judge", "judge_infeasible", "note_refinement", "rank_causes"]

_UNIT = WRENCH_UNITS
_IMPULSE_UNIT = {"N": "N·s", "N·m": "N·m·s"}


@dataclass(frozen=True)
class Cause:
    """One reason a run is not ok (or, kind "explanation", why it missed).

    kind : "infeasible", "simulation", "position", "attitude", "saturation",
    "surfacing", "expectation" (rules), "unholdable", "unattainable", "unstable" or
    "refinement" (explanations).  text : one sentence with
    its numbers and units.  values : the numbers, for JSON.
    """

    kind: str
    text: str
    values: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The cause as JSON-ready values.

        Returns
        -------
        dict
            kind, text and the cause's numbers.
        """
        return {"kind": self.kind, "text": self.text, **self.values}


@dataclass(frozen=True)
class Verdict:
    """ok, the causes (rules broken first, then explanations) and the one-line cause.

    ``status`` (docs/conventions.md): "success" when ok; otherwise "infeasible" (no
    plan to fly), "diverged" (the simulation did not reach its end) or "missed" (flown,
    but a rule is broken), from the first cause.
    reproduction : None for ordinary missions; for missions with ``[expect]``, whether
    the flown miss lies in the expected range.
    shares : the counterfactual flights of a miss, largest share first
    (:class:`geoauv.mission.attribution.Share`; empty until :func:`rank_causes`).
    """

    ok: bool
    causes: tuple[Cause, ...]
    summary: str
    reproduction: bool | None = None
    shares: tuple[Any, ...] = ()

    @property
    def status(self) -> str:
        """"success", "infeasible", "diverged" or "missed" (see the class doc)."""
        if self.ok:
            return "success"
        first = self.causes[0].kind if self.causes else ""
        return {"infeasible": "infeasible", "simulation": "diverged"}.get(first, "missed")

    @property
    def cause(self) -> str:
        """The cause in one line (without the OK / NOT OK prefix)."""
        return self.summary

    @property
    def headline(self) -> str:
        """The first line a user reads: "OK: …" or "NOT OK: …"."""
        return ("OK: " if self.ok else "NOT OK: ") + self.summary

    def to_json(self) -> dict[str, Any]:
        """The verdict as JSON-ready values.

        Returns
        -------
        dict
            status, ok, cause (the one-line summary), reproduction, causes and
            attribution (the counterfactual flights of a miss, largest share first).
        """
        return {"status": self.status, "ok": self.ok, "cause": self.summary,
                "reproduction": self.reproduction,
                "causes": [c.to_json() for c in self.causes],
                "attribution": [s.to_json() for s in self.shares]}


def _explanations(mission: Mission, goal: Any, flight: Flight | None,
                  assessment: PathAssessment | None) -> list[Cause]:
    out: list[Cause] = []
    # a goal attitude whose gravity/buoyancy moment lies outside the inputs cannot be
    # held at rest: the vehicle must leave it once the plan ends
    params = parameters_of(mission.vehicle)
    hold = -restoring_wrench(params, np.asarray(goal[0], dtype=float))
    off = hold @ mission.inputs.unattainable_projector(params.metric).T
    if float(np.abs(off).max()) > 1e-3:
        k = int(np.argmax(np.abs(off)))
        unit = _UNIT[AXIS_NAMES[k]]
        out.append(Cause(
            "unholdable",
            f"the goal attitude cannot be held at rest: the inputs cannot give the "
            f"{abs(off[k]):.3g} {unit} of {AXIS_NAMES[k]} that gravity and buoyancy ask there",
            {"axis": AXIS_NAMES[k], "wrench": float(off[k]), "unit": unit}))
    if flight is not None:
        c = flight.schedule.controls
        # "full" asks for everything and reports what lies outside the inputs; "in-span"
        # drops that part; "off" leaves the whole potential wrench uncompensated
        part = c.unattainable if c.potential == "full" else c.dropped
        verb = ("the plan leaves uncompensated (potential 'off')" if c.potential == "off"
                else "the inputs could not give")
        if c.t.size > 1:
            peaks = np.max(np.abs(part), axis=0)
            impulse = np.asarray(np.trapezoid(part, c.t, axis=0), dtype=float)
            for k in np.argsort(-peaks):
                if peaks[k] <= 1e-3:
                    break
                unit = _UNIT[AXIS_NAMES[k]]
                out.append(Cause(
                    "unattainable",
                    f"{verb} {AXIS_NAMES[k]} {peaks[k]:.3g} {unit} (peak), impulse "
                    f"{abs(impulse[k]):.3g} {_IMPULSE_UNIT[unit]}",
                    {"axis": AXIS_NAMES[k], "peak": float(peaks[k]),
                     "impulse": float(impulse[k]), "unit": unit,
                     "policy": c.potential}))
        if c.potential != "full" and c.t.size > 1:
            # the motion's own wrench outside the inputs: a refined chain whose free field
            # the solver left short of its decoupling condition (the allocator gives the
            # rest; the flight shows what that does)
            peaks = np.max(np.abs(c.unattainable), axis=0)
            k = int(np.argmax(peaks))
            if peaks[k] > 1e-3:
                unit = _UNIT[AXIS_NAMES[k]]
                out.append(Cause(
                    "not-decoupling",
                    f"the motion itself asks {AXIS_NAMES[k]} {peaks[k]:.3g} {unit} (peak) "
                    "outside the inputs (a segment not exactly a decoupling motion); the "
                    "thrusters give the rest",
                    {"axis": AXIS_NAMES[k], "peak": float(peaks[k]), "unit": unit}))
    if assessment is not None:
        for t0, t1, rate, growth in assessment.unstable:
            out.append(Cause(
                "unstable",
                f"open-loop unstable from {t0:.1f} s to {t1:.1f} s: an attitude error grows "
                f"at up to {rate:.2g} /s (×{growth:.3g} over the stretch)",
                {"start": t0, "end": t1, "max_rate_per_s": rate, "growth": growth}))
    return out


def _in_span_shortfall(flight: Flight, mission: Mission) -> list[Cause]:
    """Saturation intervals at which the bounded allocation falls short inside W."""
    alloc = flight.schedule.allocation
    basis = mission.inputs.basis
    resid = alloc.residual @ (basis @ basis.T).T
    short = np.linalg.norm(resid, axis=1)
    scale = np.maximum(1.0, np.linalg.norm(alloc.wrench, axis=1))
    bad = short > 1e-6 * scale
    out = []
    for sat in alloc.saturations:
        window = (alloc.t >= sat.start - 1e-12) & (alloc.t <= sat.end + 1e-12)
        if np.any(bad & window):
            force = float(np.linalg.norm(resid[window][:, :3], axis=1).max())
            moment = float(np.linalg.norm(resid[window][:, 3:], axis=1).max())
            missing = " and ".join(f"{x:.3g} {u}" for x, u in ((force, "N of force"),
                                                              (moment, "N·m of moment"))
                                   if x > 1e-9) or "a negligible part"
            out.append(Cause(
                "saturation",
                f"thruster {sat.thruster + 1} ({sat.name}) saturates from {sat.start:.2f} s to "
                f"{sat.end:.2f} s: {sat.requested:.3g} N asked of a {sat.limit:.3g} N limit, "
                f"{missing} not given",
                {"thruster": sat.thruster + 1, "name": sat.name, "start": sat.start,
                 "end": sat.end, "requested": sat.requested, "limit": sat.limit,
                 "shortfall": float(short[window].max()), "shortfall_force": force,
                 "shortfall_moment": moment}))
    return out


def _shown(value: float) -> str:
    """A final error for a sentence, 3 significant digits; below 1e-9 (m or degrees) it
    is rounding, not a miss, and reads 0 (so the same run reads the same everywhere)."""
    return "0" if abs(value) < 1e-9 else f"{value:.3g}"


def judge_infeasible(reason: str) -> Verdict:
    """The verdict of a mission with nothing to fly.

    Parameters
    ----------
    reason : str
        Why the plan is infeasible.

    Returns
    -------
    Verdict
        Not ok, status "infeasible".
    """
    cause = Cause("infeasible", f"infeasible: {reason}")
    return Verdict(False, (cause,), cause.text)


def judge(mission: Mission, plan: Plan | None, flight: Flight, *, reproduction: bool = True
          ) -> Verdict:
    """The verdict of a flown plan (module doc).

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan or None
        The plan; None for a schedule that no kinematic chain produced (the direct
        method, :mod:`geoauv.mission.polish`): then there is no chain to be infeasible
        or to assess, and the goal is the mission's.
    flight : Flight
        Its flight.
    reproduction : bool
        Judge a mission with ``[expect]`` against its stated expectation (the open-loop
        reproduction of a seed experiment); False judges it against the tolerance, as a
        feedback flight is (it reproduces nothing the seed flew).

    Returns
    -------
    Verdict
        ok, the causes and the one-line summary.
    """
    tol = mission.tolerance
    broken: list[Cause] = []
    sim = flight.simulation
    if plan is not None and not plan.feasible:
        broken.append(Cause("infeasible", f"infeasible: {plan.reason}"))
    if sim.status != "success":
        broken.append(Cause("simulation", f"simulation {sim.status}: {sim.message}",
                            {"status": sim.status}))
    pos, att = flight.final_position_error, flight.final_attitude_error_deg
    expect = mission.expect if reproduction else None
    reproduced: bool | None = None
    if expect is not None:
        reproduced = True
        for label, value, unit, key, wanted in (
                ("position", pos, " m", "final_position_error", expect.final_position_error),
                ("attitude", att, "°", "final_attitude_error_deg",
                 expect.final_attitude_error_deg)):
            if wanted is None:
                continue
            lo, hi = wanted
            if not lo <= value <= hi:
                reproduced = False
                broken.append(Cause(
                    "expectation", f"final {label} {value:.3g}{unit} from the goal, expected "
                    f"{lo:g}–{hi:g}{unit}", {key: value, "expected": [lo, hi]}))
    else:
        if not pos <= tol.position:
            per = flight.error_per_axis
            worst = max(("x", "y", "z"), key=lambda a: abs(per[a]))
            broken.append(Cause(
                "position", f"final position {pos:.3g} m from the goal (tolerance "
                f"{tol.position:g} m), most of it in {worst} ({per[worst]:+.3g} m)",
                {"final_position_error": pos, "tolerance": tol.position}))
        if not att <= tol.attitude_deg:
            broken.append(Cause(
                "attitude", f"final attitude {att:.3g}° from the goal (tolerance "
                f"{tol.attitude_deg:g}°)",
                {"final_attitude_error_deg": att, "tolerance": tol.attitude_deg}))
    broken += _in_span_shortfall(flight, mission)
    if not tol.allow_surface and flight.surfaced():
        broken.append(Cause(
            "surfacing", f"the vehicle surfaces: {-flight.min_depth:.3g} m above the surface "
            f"at {flight.min_depth_time:.1f} s",
            {"min_depth": flight.min_depth, "time": flight.min_depth_time,
             "allowance": SURFACE_ALLOWANCE}))
    assessment = None if plan is None else plan.assessment
    if (plan is not None and assessment is None and plan.trajectory is not None
            and plan.segments):
        assessment = assess_path(mission.vehicle, plan.trajectory, mission.inputs)
    why = _explanations(mission, mission.goal if plan is None else plan.goal, flight,
                        assessment)
    ok = not broken
    if ok:
        if expect is not None:
            summary = (f"reproduces the expected miss — final position {_shown(pos)} m, "
                       f"attitude {_shown(att)}° from the goal")
            if why:
                summary += f"; {why[0].text}"
        else:
            summary = (f"ends {_shown(pos)} m and {_shown(att)}° from the goal (tolerance "
                       f"{tol.position:g} m, {tol.attitude_deg:g}°), no saturation, "
                       "below the surface")
        return Verdict(True, tuple(why), summary, reproduced)
    first = broken[0].text
    if why and broken[0].kind in ("position", "attitude", "surfacing", "expectation"):
        first += f": {why[0].text}"
    more = f" (+{len(broken) - 1} more)" if len(broken) > 1 else ""
    return Verdict(False, tuple(broken + why), f"{first}{more}", reproduced)


#: which causes a counterfactual flight removes (attribution kind → cause kinds)
_REMOVES = {"saturation": ("saturation",), "missing-potential": ("unattainable", "unholdable"),
            "not-decoupling": ("not-decoupling",), "discretisation": ("discretisation",)}
#: a share below this (in tolerance units) does not lead a verdict
LEADING_SHARE = 0.05


def rank_causes(verdict: Verdict, shares: Any, mission: Mission | None = None,
                step: float | None = None) -> Verdict:
    """The verdict of a miss with its causes ranked by what they did to the flight.

    Each share is a counterfactual flight with one cause removed
    (:func:`geoauv.mission.attribution.attribute_miss`).  The headline keeps the rule the
    run broke and leads with the cause of the largest positive share, with what the
    flight would have done without it; the other explanations follow, ranked by share
    (those no counterfactual measures keep their place after them).

    Parameters
    ----------
    verdict : Verdict
        The verdict of :func:`judge` (not ok).
    shares : sequence of Share
        The counterfactual flights, any order.
    mission : Mission, optional
        The mission (unused; kept for symmetry with :func:`judge`).
    step : float, optional
        The schedule step, s (names the discretisation cause).

    Returns
    -------
    Verdict
        The same rules and explanations, reordered, with ``shares`` set.
    """
    ranked = sorted(shares, key=lambda x: -x.share)
    if verdict.ok or not ranked:
        return Verdict(verdict.ok, verdict.causes, verdict.summary, verdict.reproduction,
                       tuple(ranked))
    rules = [c for c in verdict.causes if c.kind in _RULES]
    why = [c for c in verdict.causes if c.kind not in _RULES]
    order: list[Cause] = []
    lead: tuple[Cause, Any] | None = None
    for share in ranked:
        kinds = _REMOVES[share.kind]
        matched = [c for c in rules + why if c.kind in kinds and c not in order]
        if not matched and share.kind == "discretisation" and share.share >= LEADING_SHARE:
            matched = [Cause("discretisation",
                             "the thrust is held in steps" + (f" of {step:g} s" if step else "")
                             + " between the control samples",
                             {"step": step})]
        if matched and lead is None and share.share >= LEADING_SHARE:
            lead = (matched[0], share)
        order += matched
    rest_why = [c for c in why if c not in order]
    causes = tuple(rules + [c for c in order if c not in rules] + rest_why)
    first = rules[0] if rules else verdict.causes[0]
    if lead is not None:
        cause, share = lead
        text = cause.text
        sats = [c for c in rules if c.kind == "saturation"]
        if cause.kind == "saturation" and len(sats) > 1:
            others = sorted({int(c.values["thruster"]) for c in sats} - {
                int(cause.values["thruster"])})
            text += (f", and {len(sats) - 1} more saturation interval(s)"
                     + (" on thruster(s) " + ", ".join(map(str, others)) if others else ""))
        head = first.text if cause is first else f"{first.text}: {text}"
        summary = f"{head} ({share.text})"
        told = {id(first), id(cause)} | ({id(c) for c in sats} if cause.kind == "saturation"
                                         else set())
        more = sum(1 for c in rules if id(c) not in told)
        if more:
            summary += f" (+{more} more)"
    else:
        summary = verdict.summary
        if ranked and ranked[0].share < LEADING_SHARE and first.kind in ("position", "attitude"):
            summary += ("; no single cause removed brings it closer ("
                        + ", ".join(s.kind for s in ranked) + " tried)")
    return Verdict(False, causes, summary, verdict.reproduction, tuple(ranked))


def note_refinement(verdict: Verdict, refinement: Any) -> Verdict:
    """The verdict of a miss with why the refinement stopped short of the goal.

    A refined plan that misses has had its drift corrected as far as the refinement got:
    the cause says why it stopped (its flights and budget), and the one-line summary ends
    with it.

    Parameters
    ----------
    verdict : Verdict
        The verdict of the run.
    refinement : RefineReport or None
        What the refinement did (:class:`geoauv.mission.refine.RefineReport`).

    Returns
    -------
    Verdict
        The same verdict when it is ok, the refinement converged or there was none;
        else with a "refinement" cause after the others.
    """
    if verdict.ok or refinement is None or refinement.converged:
        return verdict
    text = f"the refinement stopped short of the goal: {refinement.reason}"
    cause = Cause("refinement", text, {"flights": refinement.iterations,
                                       "reason": refinement.reason})
    return Verdict(False, (*verdict.causes, cause), f"{verdict.summary}; {text}",
                   verdict.reproduction, verdict.shares)


_RULES = ("infeasible", "simulation", "position", "attitude", "saturation", "surfacing",
          "expectation")
