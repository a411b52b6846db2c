"""The figures table of docs/benchmarks.md: shared by run.py (every benchmark without a
Markdown of its own) and the benchmarks whose Markdown adds a section to that table."""

from __future__ import annotations

from typing import Any


def flatten(prefix: str, value: Any, out: dict) -> None:
    """Every number of ``value`` into ``out`` under a dotted key (lists by their items'
    ``name`` or ``case`` when they have one, else their index)."""
    if isinstance(value, dict):
        for k, v in value.items():
            flatten(f"{prefix}.{k}" if prefix else k, v, out)
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            label = v.get("name", v.get("case", i)) if isinstance(v, dict) else i
            flatten(f"{prefix}[{label}]", v, out)
    elif isinstance(value, bool):
        out[prefix] = float(value)
    elif isinstance(value, int | float):
        out[prefix] = float(value)


def flat_section(name: str, figures: Any) -> list[str]:
    """The section ``## name`` with one row per number of ``figures``."""
    flat: dict[str, float] = {}
    flatten("", figures, flat)
    return [f"## {name}", "", "| figure | value |", "|---|---|",
            *[f"| {k} | {v:.6g} |" for k, v in flat.items()], ""]
