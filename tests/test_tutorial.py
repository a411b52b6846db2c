"""Every geoauv command in docs/tutorial.md runs and exits as the tutorial says."""

from __future__ import annotations

import os
import re
import shlex
from pathlib import Path

import pytest

from geoauv.cli import main

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = [
    line.strip()
    for block in re.findall(r"```sh\n(.*?)```", (ROOT / "docs" / "tutorial.md").read_text(), re.S)
    for line in block.splitlines()
    if line.strip().startswith("geoauv ")
]


def test_tutorial_has_commands():
    assert len(COMMANDS) >= 8


@pytest.mark.parametrize("command", COMMANDS)
def test_tutorial_command(command, tmp_path, capsys):
    args = shlex.split(command)[1:]
    if args[0] == "demo":
        args = ["demo", "--out", str(tmp_path / "demo")]
    if "--out" in args:
        i = args.index("--out")
        args[i + 1] = str(tmp_path / Path(args[i + 1]).name)
    old = os.getcwd()
    os.chdir(ROOT)
    try:
        code = main(args)
    finally:
        os.chdir(old)
    out = capsys.readouterr().out
    assert code == 0, (command, out[-2000:])
    assert out.strip()


def test_readme_library_example_runs():
    """The README's Python snippet runs as printed."""
    text = (ROOT / "README.md").read_text()
    code = re.search(r"## Library\n\n```python\n(.*?)```", text, re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})
