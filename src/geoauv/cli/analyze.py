"""``geoauv analyze``: controllability and the decoupling vector fields of an input set."""

from __future__ import annotations

import argparse
from typing import Any

from .._files import check_vehicle_argument
from ..errors import InputError
from .common import (
    EXAMPLES,
    EXIT_NOT_OK,
    EXIT_OK,
    add_input_flags,
    check_input_flags,
    floats,
    input_set_from,
    number,
    print_json,
    thruster_names,
    yes,
)

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """Add ``analyze`` to the CLI's subparsers.

    Parameters
    ----------
    sub : the action returned by ``add_subparsers`` of the CLI's parser.
    """
    p = sub.add_parser(
        "analyze", help="controllability and decoupling vector fields of an input set",
        description="Controllability verdicts (accessibility, STLCC sufficient condition "
                    "with its bad symmetric products, kinematic controllability) and the "
                    "complete set of decoupling vector fields of an input set.",
        epilog="Examples:\n  geoauv analyze odin --axes 3,4,5\n"
               "  geoauv analyze bluerov2-heavy --failed 1,2 --json\n"
               "  geoauv analyze odin --axes 3,4,5 --check 0,0,1,0,0,0\n"
               "  geoauv analyze odin --axes 1,2,4,5 --certify",
        formatter_class=EXAMPLES)
    p.add_argument("vehicle", help="preset name or vehicle TOML file")
    add_input_flags(p)
    p.add_argument("--exact", choices=["yes", "no"], help="force exact or numeric arithmetic")
    p.add_argument("--check", help="is this twist v1,...,v6 decoupling? prints the residual")
    p.add_argument("--certify", action="store_true",
                   help="certify exactly (sympy, the 'exact' extra) that the listed "
                        "decoupling fields are sound and complete; needs exact data; "
                        "exits 1 when the certificate fails")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    """Print the controllability verdicts and the decoupling vector fields (or JSON).

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    int
        The exit code: 0, or 1 when ``--certify`` could not certify the answer.
    """
    check_input_flags(args)                     # before the heavy imports
    if args.certify and args.exact == "no":
        raise InputError("--certify: expected exact arithmetic, found --exact no")
    if args.check is not None:
        floats(args.check, 6, "--check")
    check_vehicle_argument(args.vehicle)

    import numpy as np

    from ..analysis import controllability, decoupling_fields
    from ..vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    inputs = input_set_from(vehicle, args)
    exact: bool | str = "auto" if args.exact is None else args.exact == "yes"
    result = decoupling_fields(vehicle, inputs, exact=exact, certify=args.certify)
    report = controllability(vehicle.metric, inputs, result.spans())
    out: dict[str, Any] = {"vehicle": vehicle.name, "controllability": report.to_json(),
                           "decoupling": result.to_json()}
    if args.check is not None:
        twist = np.array(floats(args.check, 6, "--check"))
        res = result.residual(twist)
        out["check"] = {"twist": list(twist), "decoupling": result.is_decoupling(twist),
                        "residual": res}
    code = EXIT_OK
    if result.certificate is not None and not result.certificate.certified:
        code = EXIT_NOT_OK
    if args.json:
        print_json(out)
        return code
    print(f"{vehicle.name}, inputs {inputs.label} (rank {inputs.rank}; "
          f"missing wrench directions: {inputs.missing_axes_text()})")
    if inputs.thrusters is not None:
        print("  input fields: " + ", ".join(
            f"{vehicle.thrusters[k].name} (thruster {k + 1})" for k in inputs.thrusters))
    print(f"  configuration accessible: {yes(report.accessible)} "
          f"(rank {report.accessibility_rank}"
          + (f", misses {report.accessibility_missing})" if not report.accessible else ")"))
    print(f"  small-time locally configuration controllable: {report.stlcc_verdict}")
    for b in report.bad_products:          # the ones that decide, by name
        if not b.neutralised:
            print(f"    bad symmetric product {thruster_names(b.name, vehicle)} "
                  f"(degree {b.degree}): NOT neutralised")
    fine: dict[int, int] = {}
    for b in report.bad_products:
        if b.neutralised:
            fine[b.degree] = fine.get(b.degree, 0) + 1
    for degree, count in sorted(fine.items()):
        print(f"    {count} bad symmetric product(s) of degree {degree}: neutralised "
              "(--json lists them)")
    kin = report.kinematically_controllable
    print(f"  kinematically controllable (Prop. 4.1): {yes(kin)} (rank {report.kinematic_rank}"
          + (f", misses {report.kinematic_missing})" if not kin else ")"))
    mode = "exact" if result.exact else f"numeric, tol {result.tolerance:g}"
    print(f"  decoupling vector fields ({mode}), V = sum v_i X_i:")
    if not result.components:
        print("    none")
    pieces = {name: n for name, _, n in result.families()}
    shown: set[str] = set()
    for c in result.components:
        if pieces[c.name] > 1:
            # one family in one piece per sign pattern of the drag-relevant speeds: the
            # pieces' equations differ only in the drag signs (--json lists every one)
            if c.name not in shown:
                shown.add(c.name)
                print(f"    - {c.name}: {pieces[c.name]} one-sided pieces, one per sign "
                      "pattern (--json lists them)")
            continue
        print(f"    - {c.name}: dimension {c.dimension}")
        for e in c.equations:
            print(f"        {e}")
        if c.signs is not None:
            print(f"        one-sided: {c.one_sided}; allowed sign patterns {list(c.signs)}")
    for note in result.notes:
        print(f"  note: {note}")
    if result.certificate is not None:
        print(f"  certificate: {result.certificate.summary()}")
    if args.check is not None:
        chk = out["check"]
        print(f"  check {args.check}: {'decoupling' if chk['decoupling'] else 'NOT decoupling'}"
              " (residuals, N or N·m per unit field: "
              + ", ".join(f"{k} {number(v, '', 3)}" for k, v in chk["residual"].items()) + ")")
    return code
