"""The seed's statements on decoupling vector fields, transcribed as data (for comparison).

R. N. Smith's thesis (2008) states, for the diagonal metric G = diag(m1, m2, m3, j1, j2,
j3) and coordinate inputs I_a⁻¹ = X_a / G_aa, a ∈ S ⊂ {1..6}, which fields are decoupling:
Theorem 5.2 (§5.4) in general terms, Appendix C case by case, §5.2.2–5.2.3 (Eq. 5.36,
Theorem 5.1, Corollaries 5.1–5.2) for one and two inputs.  Every statement is a union
of *coordinate subspaces*: "V = h_a I_a⁻¹ + h_b I_b⁻¹" is the subspace of twists
supported on {a, b} (I_a⁻¹ is a multiple of X_a for a diagonal metric).

This module is the one place where these statements are written down.  The
computation (:mod:`geoauv.analysis.decoupling`) never reads it; only
:mod:`geoauv.validation.seed_report` does, to compare.

Data
----
:data:`SEED_CLAIMS` — all 63 non-empty coordinate input sets, kinetically unique metric
    (Definition 5.1: the six entries of G distinct; the seed's standing assumption).
:data:`SEED_CLAIMS_SYMMETRIC` — the same 63 sets for the fully symmetric metric
    m1 = m2 = m3, j1 = j2 = j3 (the ODIN preset), from the seed's remarks on relaxing
    kinetic uniqueness (Corollary 5.2, Remarks C.1–C.7, the symmetry sentences of
    Theorem 5.2).  Where the seed says nothing specific the entry is derived and marked
    ``explicit=False``.

Also transcribed, for the two notational errata of docs/thesis-errata.md: the drag sign of
Eq. 2.85 / Proposition 5.1 and of Table 4, a few entries of Table 4, and Eq. 5.45.

Each :class:`SeedClaim` lists ``families``: the supports (1-based axes) of the
coordinate subspaces claimed decoupling; ``families == (S,)`` means "every field of the
input distribution is decoupling".  Pure fields contained in a listed axial or
coordinate family are not repeated unless the seed lists them.  ``families`` follows
Appendix C's per-case conclusions where it has them; ``theorem_families`` records
Theorem 5.2's (or another statement's) differing version, with the difference
explained in ``note``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

__all__ = [
    "SeedClaim", "SEED_CLAIMS", "SEED_CLAIMS_SYMMETRIC", "ALL_INPUT_SETS", "DRAG_SIGN_EQ_2_85",
    "DRAG_SIGN_TABLE_4", "TABLE_4_ENTRIES", "eq_5_45_heave_control",
]

Families = tuple[tuple[int, ...], ...]

#: The 63 non-empty subsets of {1..6}, by size then lexicographically.
ALL_INPUT_SETS: tuple[tuple[int, ...], ...] = tuple(
    s for k in range(1, 7) for s in itertools.combinations(range(1, 7), k))


@dataclass(frozen=True)
class SeedClaim:
    """The seed's claim for one coordinate input set.

    families : supports of the coordinate subspaces claimed decoupling (their union is
        the claimed set of decoupling fields); ``(S,)`` is "every field".
    source : where the seed says it.
    note : remarks (disagreements between the seed's own statements, reading of garbled
        indices, printing errors).
    theorem_families : a second, differing version of the claim (Theorem 5.2 or a
        remark), or None when the seed's statements agree.
    explicit : False when the seed makes no statement specific to this case and the
        entry is derived from its other statements (see ``note``).
    """

    families: Families
    source: str
    note: str = ""
    theorem_families: Families | None = None
    explicit: bool = True


def _every(s: tuple[int, ...], source: str, note: str = "") -> SeedClaim:
    return SeedClaim((s,), source, note)


_C4_NOTE = (
    "Theorem C.4, read literally, claims the axial field 'on the principal axis not "
    "acted upon by a or b', which is not even in the input distribution; App. C.1.3's "
    "per-case conclusion (axial field plus the pure field of the third input, as in "
    "Theorem 5.2 Case 3.3) is used.")
_C3_NOTE = (
    "Theorem 5.2 Case 3.3 says every field is decoupling for mixed inputs on three "
    "distinct axes; App. C.1.3 and Theorem C.3 say pure fields only for two rotations "
    "and one translation. App. C is used; Theorem 5.2's version is theorem_families.")
_C2_SOURCE = "App. C.1.3 '{}', Theorem C.2; Theorem 5.2 Case 3.3"
_AXIAL3_SOURCE = "App. C.1.3 '{}'; Theorem 5.2 Case 3.3 (axial field plus another input)"
_TYPO_NOTE = " App. C prints the inputs of this case as I1, I4, I6 (a typo)."

_CASE51_NOTE = (
    "Theorem 5.2 Case 5.1 (with k the missing rotation) lists (a) axial fields plus "
    "h_{{k-3}}I_{{k-3}}, (b) 'coordinate motions h_a I_a + h_b I_b + h_{{k-3}} I_{{k-3}}, "
    "a, b in U - (k-3)', which read literally is the three translations {{1,2,3}}, "
    "(c) {{k-3, b}}, (d) {{k-3}}: it lacks App. C's coordinate fields {} and adds {{1,2,3}}. "
    "App. C.3.1 / Theorem C.9 is used; the literal Theorem 5.2 version is "
    "theorem_families.")
_CASE52_NOTE = (
    "Theorem 5.2 Case 5.2 (k the missing translation) prints the axial fields as "
    "'h_a I_a + h_{{a+3}} I_{{a+3}}, a in V - (k+3)' (read as the axial fields on the axes "
    "a - 3), the coordinate field {{4,5,6}}, {{k+3, b}} and {{k+3}}; it lacks App. C's "
    "coordinate field {}. App. C.3.2 / Theorem C.10 is used; the Theorem 5.2 version is "
    "theorem_families.")

SEED_CLAIMS: dict[tuple[int, ...], SeedClaim] = {
    # ---- one input: §5.2.2, Theorem 5.2 Case 1 --------------------------------------
    **{(a,): SeedClaim(((a,),), "§5.2.2 (Eq. 5.26); Theorem 5.2 Case 1",
                       "the pure field, i.e. every field of a one-input system")
       for a in range(1, 7)},
    # ---- two inputs: §5.2.3, Eq. 5.36, Theorem 5.1, Corollary 5.1 -------------------
    **{(a, b): (SeedClaim(((a, b),), "Eq. 5.36 (fourth line), Corollary 5.1; Theorem 5.2 "
                          "Case 2", "both inputs on one principal axis: every field")
                if b == a + 3 else
                SeedClaim(((a,), (b,)), "Eq. 5.36, Theorem 5.1; Theorem 5.2 Case 2",
                          "pure fields only"))
       for a, b in itertools.combinations(range(1, 7), 2)},
    # ---- three inputs: App. C.1, Theorem 5.2 Case 3 ----------------------------------
    (1, 2, 3): SeedClaim(((1,), (2,), (3,)), "App. C.1.1, Theorem C.1; Theorem 5.2 Case 3.1",
                         "pure translational fields"),
    (4, 5, 6): _every((4, 5, 6), "App. C.1.2; Theorem 5.2 Case 3.2"),
    (1, 2, 6): _every((1, 2, 6), _C2_SOURCE.format("1,2,6")),
    (2, 3, 4): _every((2, 3, 4), _C2_SOURCE.format("2,3,4")),
    (1, 3, 5): _every((1, 3, 5), _C2_SOURCE.format("1,3,5")),
    (1, 5, 6): SeedClaim(((1,), (5,), (6,)), "App. C.1.3 '1,5,6', Theorem C.3",
                         _C3_NOTE, theorem_families=((1, 5, 6),)),
    (2, 4, 6): SeedClaim(((2,), (4,), (6,)), "App. C.1.3 '2,4,6', Theorem C.3",
                         _C3_NOTE, theorem_families=((2, 4, 6),)),
    (3, 4, 5): SeedClaim(((3,), (4,), (5,)), "App. C.1.3 '3,4,5', Theorem C.3",
                         _C3_NOTE, theorem_families=((3, 4, 5),)),
    (1, 2, 4): SeedClaim(((1, 4), (2,)), _AXIAL3_SOURCE.format("1,2,4"), _C4_NOTE),
    (1, 2, 5): SeedClaim(((2, 5), (1,)), _AXIAL3_SOURCE.format("1,2,5"), _C4_NOTE),
    (2, 3, 5): SeedClaim(((2, 5), (3,)), _AXIAL3_SOURCE.format("2,3,5"), _C4_NOTE),
    (2, 3, 6): SeedClaim(((3, 6), (2,)), _AXIAL3_SOURCE.format("2,3,6"), _C4_NOTE),
    (1, 3, 4): SeedClaim(((1, 4), (3,)), _AXIAL3_SOURCE.format("1,3,4"), _C4_NOTE),
    (1, 3, 6): SeedClaim(((3, 6), (1,)), _AXIAL3_SOURCE.format("1,3,6"), _C4_NOTE),
    (1, 4, 5): SeedClaim(((1, 4), (5,)), _AXIAL3_SOURCE.format("1,4,5"), _C4_NOTE),
    (1, 4, 6): SeedClaim(((1, 4), (6,)), _AXIAL3_SOURCE.format("1,4,6"), _C4_NOTE),
    (2, 4, 5): SeedClaim(((2, 5), (4,)), _AXIAL3_SOURCE.format("2,4,5"), _C4_NOTE),
    (2, 5, 6): SeedClaim(((2, 5), (6,)), _AXIAL3_SOURCE.format("2,5,6"),
                         _C4_NOTE + _TYPO_NOTE),
    (3, 4, 6): SeedClaim(((3, 6), (4,)), _AXIAL3_SOURCE.format("3,4,6"), _C4_NOTE),
    (3, 5, 6): SeedClaim(((3, 6), (5,)), _AXIAL3_SOURCE.format("3,5,6"),
                         _C4_NOTE + _TYPO_NOTE),
    # ---- four inputs: App. C.2, Theorem 5.2 Case 4 -----------------------------------
    # three translations, one rotation (C.2.1, Theorem C.5, Case 4.1)
    (1, 2, 3, 4): SeedClaim(((2, 3, 4), (1, 4)), "App. C.2.1 '1,2,3,4', Theorem C.5; "
                            "Theorem 5.2 Case 4.1", "coordinate field or axial field"),
    (1, 2, 3, 5): SeedClaim(((1, 3, 5), (2, 5)), "App. C.2.1 '1,2,3,5', Theorem C.5; "
                            "Theorem 5.2 Case 4.1", "coordinate field or axial field"),
    (1, 2, 3, 6): SeedClaim(((1, 2, 6), (3, 6)), "App. C.2.1 '1,2,3,6', Theorem C.5; "
                            "Theorem 5.2 Case 4.1", "coordinate field or axial field"),
    # three rotations, one translation (C.2.2, Theorem C.6, Case 4.2)
    (1, 4, 5, 6): SeedClaim(((4, 5, 6), (1, 4)), "App. C.2.2 '1,4,5,6', Theorem C.6; "
                            "Theorem 5.2 Case 4.2", "coordinate field or axial field"),
    (2, 4, 5, 6): SeedClaim(((4, 5, 6), (2, 5)), "App. C.2.2 '2,4,5,6', Theorem C.6; "
                            "Theorem 5.2 Case 4.2", "coordinate field or axial field"),
    (3, 4, 5, 6): SeedClaim(((4, 5, 6), (3, 6)), "App. C.2.2 '3,4,5,6', Theorem C.6; "
                            "Theorem 5.2 Case 4.2", "coordinate field or axial field"),
    # two translations, two rotations, two principal axes repeated (Theorem C.7)
    **{s: SeedClaim(((s[0], s[2]), (s[1], s[3])),
                    f"App. C.2.3 '{','.join(map(str, s))}' (computation only), Theorem C.7; "
                    "Theorem 5.2 Case 4.3",
                    "pure fields or axial fields (the pure fields lie in the axial ones); "
                    "Case 4.3 prints 'a = 1 or a = j' for 'a = i or a = j'")
       for s in [(1, 2, 4, 5), (1, 3, 4, 6), (2, 3, 5, 6)]},
    # two translations, two rotations, one principal axis repeated (Theorem C.8)
    (1, 2, 4, 6): SeedClaim(((1, 2, 6), (1, 4)), "App. C.2.3 '1,2,4,6', Theorem C.8; "
                            "Theorem 5.2 Case 4.3", "coordinate field or axial field"),
    (1, 2, 5, 6): SeedClaim(((1, 2, 6), (2, 5)), "App. C.2.3 '1,2,5,6', Theorem C.8; "
                            "Theorem 5.2 Case 4.3", "coordinate field or axial field"),
    (1, 3, 4, 5): SeedClaim(((1, 3, 5), (1, 4)), "App. C.2.3 '1,3,4,5', Theorem C.8; "
                            "Theorem 5.2 Case 4.3", "coordinate field or axial field"),
    (1, 3, 5, 6): SeedClaim(((1, 3, 5), (3, 6)), "App. C.2.3 '1,3,5,6', Theorem C.8; "
                            "Theorem 5.2 Case 4.3", "coordinate field or axial field"),
    (2, 3, 4, 5): SeedClaim(((2, 3, 4), (2, 5)), "App. C.2.3 '2,3,4,5', Theorem C.8; "
                            "Theorem 5.2 Case 4.3", "coordinate field or axial field"),
    (2, 3, 4, 6): SeedClaim(((2, 3, 4), (3, 6)), "App. C.2.3 '2,3,4,6', Theorem C.8; "
                            "Theorem 5.2 Case 4.3", "coordinate field or axial field"),
    # ---- five inputs: App. C.3, Theorem 5.2 Case 5 -----------------------------------
    (1, 2, 3, 4, 5): SeedClaim(
        ((2, 3, 4), (1, 3, 5), (2, 3, 5), (1, 3, 4)),
        "App. C.3.1 '1,2,3,4,5', Theorem C.9; Theorem 5.2 Case 5.1",
        "'one of h1, h2 and one of h4, h5 must be zero'. " + _CASE51_NOTE.format(
            "{2,3,4}, {1,3,5}"),
        theorem_families=((1, 3, 4), (2, 3, 5), (1, 2, 3), (1, 3), (2, 3), (3,))),
    (1, 2, 3, 4, 6): SeedClaim(
        ((2, 3, 4), (1, 2, 6), (2, 3, 6), (1, 2, 4)),
        "App. C.3.1 '1,2,3,4,6', Theorem C.9; Theorem 5.2 Case 5.1",
        "'one of h1, h3 and one of h4, h6 must be zero'. " + _CASE51_NOTE.format(
            "{2,3,4}, {1,2,6}"),
        theorem_families=((1, 2, 4), (2, 3, 6), (1, 2, 3), (1, 2), (2, 3), (2,))),
    (1, 2, 3, 5, 6): SeedClaim(
        ((1, 3, 5), (1, 2, 6), (1, 2, 5), (1, 3, 6)),
        "App. C.3.1 '1,2,3,5,6', Theorem C.9; Theorem 5.2 Case 5.1",
        "'one of h2, h3 and one of h5, h6 must be zero'. " + _CASE51_NOTE.format(
            "{1,3,5}, {1,2,6}"),
        theorem_families=((1, 2, 5), (1, 3, 6), (1, 2, 3), (1, 2), (1, 3), (1,))),
    (1, 2, 4, 5, 6): SeedClaim(
        ((4, 5, 6), (1, 2, 6), (2, 5, 6), (1, 4, 6)),
        "App. C.3.2 '1,2,4,5,6', Theorem C.10; Theorem 5.2 Case 5.2",
        "'one of h1, h5 and one of h2, h4 must be zero'. " + _CASE52_NOTE.format("{1,2,6}"),
        theorem_families=((1, 4, 6), (2, 5, 6), (4, 5, 6), (4, 6), (5, 6), (6,))),
    (1, 3, 4, 5, 6): SeedClaim(
        ((4, 5, 6), (1, 3, 5), (3, 5, 6), (1, 4, 5)),
        "App. C.3.2 '1,3,4,5,6', Theorem C.10; Theorem 5.2 Case 5.2",
        "'one of h1, h6 and one of h3, h4 must be zero'. " + _CASE52_NOTE.format("{1,3,5}"),
        theorem_families=((1, 4, 5), (3, 5, 6), (4, 5, 6), (4, 5), (5, 6), (5,))),
    (2, 3, 4, 5, 6): SeedClaim(
        ((4, 5, 6), (2, 3, 4), (2, 4, 5), (3, 4, 6)),
        "App. C.3.2 '2,3,4,5,6', Theorem C.10; Theorem 5.2 Case 5.2",
        "'one of h2, h6 and one of h3, h5 must be zero'. " + _CASE52_NOTE.format("{2,3,4}"),
        theorem_families=((2, 4, 5), (3, 4, 6), (4, 5, 6), (4, 5), (4, 6), (4,))),
    # ---- six inputs -------------------------------------------------------------------
    (1, 2, 3, 4, 5, 6): _every((1, 2, 3, 4, 5, 6), "App. C.4; Theorem 5.2 Case 6",
                               "fully actuated"),
}


# ---------------------------------------------------------------------------------------
# fully symmetric metric m1 = m2 = m3, j1 = j2 = j3 (ODIN)
# ---------------------------------------------------------------------------------------
def _union(*fams: Families) -> Families:
    out: list[tuple[int, ...]] = []
    for fam in fams:
        for f in fam:
            f = tuple(sorted(f))
            if f not in out:
                out.append(f)
    return tuple(out)


def _same_kind_pairs(s: tuple[int, ...]) -> Families:
    """Two-input subsets of S that Corollary 5.2 makes entirely decoupling."""
    u = [a for a in s if a <= 3]
    v = [a for a in s if a >= 4]
    return tuple(itertools.combinations(u, 2)) + tuple(itertools.combinations(v, 2))


def _symmetric_claims() -> dict[tuple[int, ...], SeedClaim]:
    out: dict[tuple[int, ...], SeedClaim] = {}
    c5 = ("App. C Remark C.5: letting m1 = m2 = m3 and j1 = j2 = j3 'yields no additional "
          "decoupling vector fields' with four inputs")
    for s in ALL_INPUT_SETS:
        base = SEED_CLAIMS[s]
        u = [a for a in s if a <= 3]
        v = [a for a in s if a >= 4]
        n = len(s)
        if n == 1 or n == 6:
            out[s] = base
        elif n == 2:
            if len(u) == 2 or len(v) == 2:
                out[s] = _every(s, "Corollary 5.2", "m_a = m_b (or j_a = j_b): every field")
            else:
                out[s] = replace(base, note=base.note + "; Corollary 5.2 does not apply to "
                                 "a translation and a rotation (Eq. 5.36, third and fourth "
                                 "lines, do not depend on equal entries)")
        elif n == 3 and (len(u) == 3 or len(v) == 3):
            out[s] = _every(s, "Remark C.2; Theorem 5.2 Case 3.1" if u else
                            "App. C.1.2; Theorem 5.2 Case 3.2")
        elif n == 3:
            fam = _union(base.families, _same_kind_pairs(s))
            out[s] = SeedClaim(
                fam, base.source + "; Theorem 5.2 Case 3.3 (last sentence); Corollary 5.2",
                "The seed says only that relaxing kinetic uniqueness adds decoupling fields "
                "(end of App. C.1.3; Case 3.3: 'the remarks about the symmetries in the case "
                "of three translational input are valid in this case also'). Derived: the "
                "kinetically unique claim plus every two-input subset {a, b} that Corollary "
                "5.2 makes entirely decoupling (a decoupling field of fewer inputs stays "
                "decoupling).", explicit=False)
        elif n == 4 and len(u) == 3:
            out[s] = SeedClaim(
                base.families, base.source + "; " + c5,
                "Theorem 5.2 Case 4.1 instead: 'If m1 = m2 = m3, then every vector field is "
                "a decoupling vector field' (theorem_families).",
                theorem_families=(s,))
        elif n == 4 and len(v) == 3:
            out[s] = replace(base, source=base.source + "; " + c5)
        elif n == 4 and {a + 3 for a in u} == set(v):
            a, b = u
            extra: Families = ((a, b, a + 3), (a, b, b + 3), (a + 3, b + 3))
            out[s] = SeedClaim(
                _union(base.families, extra),
                base.source + "; Remark C.3 and Theorem 5.2 Case 4.3 (m_a = m_b, j_a = j_b)",
                "Remark C.3: if m_a = m_b, 'the axial motions plus a multiple of the other "
                "translational input' {a, b, a+3}, {a, b, b+3}; if j_a = j_b, {a+3, b+3}. "
                "Remark C.5 contradicts it (no additional fields).")
        elif n == 4:
            (a,) = [x for x in u if x + 3 in v]
            (c3,) = [x for x in v if x != a + 3]
            out[s] = SeedClaim(
                _union(base.families, ((a, a + 3, c3),)),
                base.source + "; Remark C.4 and Theorem 5.2 Case 4.3 (j_a = j_c)",
                "Remark C.4: if j_a = j_c, 'the axial motions plus a multiple of the other "
                "rotational input'. Remark C.5 contradicts it (no additional fields).")
        elif n == 5 and len(u) == 3:
            ra, rb = v
            (c,) = [x for x in (1, 2, 3) if x not in (ra - 3, rb - 3)]
            extra = ((ra - 3, c, ra, rb), (rb - 3, c, ra, rb), (1, 2, 3, ra),
                     (1, 2, 3, rb))
            theorem = base.theorem_families or ()
            out[s] = SeedClaim(
                _union(base.families, extra),
                base.source + "; Remark C.6 and Theorem 5.2 Case 5.1 (m_a = m_b, j_a = j_b)",
                "Remark C.6: with equal masses {i, c, a, b}, i = a-3 or b-3; with equal "
                "inertias {1, 2, 3, i}, i = a or b.",
                theorem_families=_union(theorem, extra))
        else:  # five inputs, two translations
            out[s] = replace(base, source=base.source + "; Remark C.7 and Theorem 5.2 Case "
                             "5.2 ('loosening the kinetic uniqueness assumption does not "
                             "provide any additional decoupling vector fields')")
    return out


SEED_CLAIMS_SYMMETRIC: dict[tuple[int, ...], SeedClaim] = _symmetric_claims()


# ---------------------------------------------------------------------------------------
# two notational statements checked in docs/thesis-errata.md
# ---------------------------------------------------------------------------------------
#: Sign of the drag term of ∇̃_{X_i} X_i = s·(D_i/G_ii) X_i as printed in Eq. 2.85 and
#: Proposition 5.1 (−1) and in Table 4's diagonal (+1).
DRAG_SIGN_EQ_2_85 = -1
DRAG_SIGN_TABLE_4 = +1

#: A few entries of Table 4, as printed (label "(i, j) = ∇̃_{I_i⁻¹} I_j⁻¹"): (i, j) →
#: (coefficient as a sympy-readable expression in m1..m3, j1..j3, D1..D6, axis k of X_k).
TABLE_4_ENTRIES: dict[tuple[int, int], tuple[str, int]] = {
    (1, 2): ("-(m1 - m2)/(2*j3)", 6),
    (1, 5): ("(m3 - m1)/(2*m3)", 3),
    (4, 2): ("(m3 + m2)/(2*m3)", 3),
    (5, 4): ("-(j3 - j2 + j1)/(2*j3)", 6),
    (3, 3): ("D3/m3", 3),
}


def eq_5_45_heave_control(t: float, d3: float = 115.0, m3: float = 196.0) -> float:
    """Seed Eq. 5.45 as printed: σ3(t) = D3 (τ′)² + m3 τ″ with τ(t) on [0, 8] s,
    τ′ = 15 t (8 − t)/512, τ″ = 15 (4 − t)/256 (Mission 1, 2.5 m of heave).

    Parameters
    ----------
    t : float
        Time (s), in [0, 8].
    d3 : float
        Heave drag coefficient D3 (the sign is the erratum's question).
    m3 : float
        Heave entry of the metric (kg).

    Returns
    -------
    float
        The heave force σ3 (N).
    """
    tau1 = 15.0 * t * (8.0 - t) / 512.0
    tau2 = 15.0 * (4.0 - t) / 256.0
    return d3 * tau1 ** 2 + m3 * tau2
