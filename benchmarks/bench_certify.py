"""Benchmark: the exact certificate (``analyze --certify``, issue 24) on every case the
issue names.

* ODIN, its own metric: the 63 coordinate input sets (with its drag and damping, as
  ``geoauv analyze odin --axes ...`` runs them);
* ODIN with the body origin at the centre of buoyancy (G_B = Hᵀ G H, H = [[I, r̂_B],
  [0, I]]: full translation–rotation coupling, ideal fluid): the 63 sets;
* BlueROV2 Heavy with a rational thruster layout (examples/vehicles/
  bluerov2-heavy-rational.toml, made by scripts/rational_layout.py: positions rounded to
  the millimetre, directions as integer vectors): every set of 1–4 failed thrusters whose
  remaining wrenches have rank < 6, with the vehicle's drag and linear damping (per drag
  sign pattern), and in an ideal fluid (its metric alone).

Per case, in one process: the exact classification (the baseline, measured just before)
and then its certificate, both in CPU time; the ratio certificate / classification is
what to compare across machines.  Every case's figures go to benchmarks/certify_cases.json.
Run: python benchmarks/bench_certify.py [--quick] [--json]
"""

from __future__ import annotations

import itertools
import json
import sys
import time
from pathlib import Path

import numpy as np

from geoauv import load_vehicle
from geoauv.analysis import coordinate_input_sets, decoupling_fields
from geoauv.analysis.certify import certify

ROOT = Path(__file__).resolve().parents[1]
RATIONAL_BLUEROV2 = ROOT / "examples" / "vehicles" / "bluerov2-heavy-rational.toml"
CASES = Path(__file__).resolve().parent / "certify_cases.json"


def odin_at_centre_of_buoyancy() -> np.ndarray:
    """ODIN's metric with the body origin at its centre of buoyancy: G_B = Hᵀ G H."""
    odin = load_vehicle("odin")
    r = np.asarray(odin.cb, dtype=float)
    h = np.eye(6)
    h[:3, 3:] = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    g = h.T @ odin.metric @ h
    return (g + g.T) / 2


def failure_sets(vehicle, max_failed: int = 4) -> list[tuple[int, ...]]:
    """Sets of 1..max_failed failed thrusters (1-based) leaving wrenches of rank < 6."""
    n = vehicle.n_thrusters
    out = []
    for k in range(1, max_failed + 1):
        for failed in itertools.combinations(range(1, n + 1), k):
            cols = [j for j in range(n) if j + 1 not in failed]
            if np.linalg.matrix_rank(vehicle.thruster_matrix[:, cols]) < 6:
                out.append(failed)
    return out


def cases(quick: bool = False) -> list[tuple[str, str, object, object]]:
    """(group, label, vehicle or metric, inputs) of every benchmarked case."""
    sets = coordinate_input_sets()
    if quick:
        sets = [s for s in sets if len(s) in (3, 4)][:6]
    odin = load_vehicle("odin")
    cb = odin_at_centre_of_buoyancy()
    rov = load_vehicle(str(RATIONAL_BLUEROV2))
    out: list[tuple[str, str, object, object]] = []
    out += [("odin", "{" + ",".join(map(str, s)) + "}", odin, list(s)) for s in sets]
    out += [("odin-cb", "{" + ",".join(map(str, s)) + "}", cb, list(s)) for s in sets]
    failures = failure_sets(rov)
    if quick:
        failures = [f for f in failures if len(f) == 2][:4]
    for group, model in (("bluerov2-rational", rov), ("bluerov2-rational-ideal", rov.metric)):
        for f in failures:
            cols = [j for j in range(rov.n_thrusters) if j + 1 not in f]
            out.append((group, "failed {" + ",".join(f"T{k}" for k in f) + "}",
                        model, rov.thruster_matrix[:, cols]))
    return out


def run(quick: bool = False) -> dict:
    decoupling_fields(load_vehicle("odin"), [3, 4, 5], certify=True)  # warm up imports
    rows = []
    for group, label, vehicle, inputs in cases(quick):
        t0 = time.process_time()
        result = decoupling_fields(vehicle, inputs)
        t1 = time.process_time()
        cert = certify(result)
        t2 = time.process_time()
        rows.append({"group": group, "case": label, "exact": result.exact,
                     "components": len(result.components),
                     "patterns": len(cert.patterns),
                     "steps": sum(p.tree.size() for p in cert.patterns),
                     "status": cert.status, "reasons": list(cert.reasons[:3]),
                     "analysis_s": t1 - t0, "certify_s": t2 - t1})
        print(f"{group:18s} {label:28s} {cert.status:14s} analysis {t1 - t0:7.2f} s  "
              f"certificate {t2 - t1:7.2f} s  ({len(cert.patterns)} patterns)",
              file=sys.stderr, flush=True)
    out: dict = {"quick": quick}
    for group in ("odin", "odin-cb", "bluerov2-rational", "bluerov2-rational-ideal"):
        mine = [r for r in rows if r["group"] == group]
        if not mine:
            continue
        cert_s = np.array([r["certify_s"] for r in mine])
        ana_s = np.array([r["analysis_s"] for r in mine])
        out[group] = {
            "cases": len(mine),
            "certified": sum(r["status"] == "certified" for r in mine),
            "not_certified": sum(r["status"] != "certified" for r in mine),
            "all_exact": all(r["exact"] for r in mine),
            "certify_median_s": float(np.median(cert_s)),
            "certify_max_s": float(cert_s.max()),
            "certify_total_s": float(cert_s.sum()),
            "analysis_total_s": float(ana_s.sum()),
            "certify_vs_analysis": float(cert_s.sum() / max(1e-9, ana_s.sum())),
            "slowest": max(mine, key=lambda r: r["certify_s"])["case"],
            "max_patterns": max(r["patterns"] for r in mine),
        }
    out["not_certified_cases"] = [
        {"case": f"{r['group']} {r['case']}", "reasons": r["reasons"]}
        for r in rows if r["status"] != "certified"]
    out["not_certified_total"] = len(out["not_certified_cases"])
    if not quick:  # every case's figures, beside results.json
        CASES.write_text(json.dumps(rows, indent=1) + "\n")
    return out


if __name__ == "__main__":
    res = run(quick="--quick" in sys.argv)
    if "--json" in sys.argv:
        print(json.dumps(res, indent=1))
    else:
        for key, val in res.items():
            print(f"{key}: {val}")
