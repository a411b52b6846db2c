"""The README's quick start: exactly two commands, a virtual environment first (Debian's
system Python refuses a bare ``pip install .``), the suite's duration said, and
``.ci/run`` running the README's test command."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _quick_start() -> list[str]:
    part = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return [b.strip() for b in re.findall(r"```sh\n(.*?)```", part, re.S)]


def test_quick_start_is_two_commands_in_a_venv():
    install, tests = _quick_start()
    assert "\n" not in install and "\n" not in tests
    assert install.startswith("python3 -m venv .venv && . .venv/bin/activate && ")
    assert install.endswith("pip install . && geoauv demo")
    assert tests.startswith(". .venv/bin/activate && ")
    assert tests.endswith("pip install '.[test]' && python -m pytest")
    assert "externally-managed-environment" in README
    assert re.search(r"about\s+5 CPU-minutes", README)


def test_ci_runs_the_readme_test_command():
    """`.ci/run` runs the README's test command (its own venv path, pip quiet)."""
    _, tests = _quick_start()
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    command = tests.replace(". .venv/bin/activate", '. "$VENV/bin/activate"')
    command = command.replace("pip install ", "pip install -q ")
    assert command in ci.splitlines()
