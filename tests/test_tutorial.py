"""Every geoauv command in docs/tutorial.md runs, exits as the tutorial says, and the
tutorial shows its real output.

Running this module regenerates the tutorial: the ```text block after each ```sh block is
rewritten with what the commands print now (temporary paths shown as the tutorial's own
names), and the figures in docs/images/tutorial/ are copied from the tutorial's run with
``--figures all``.  The files
are written only when they change, so a clean run leaves the checkout untouched; a change
shows up in `git diff` for review.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
from pathlib import Path

import pytest

from display_scan import below_resolution, page_text
from geoauv.cli import main

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"
IMAGES = ROOT / "docs" / "images" / "tutorial"
#: the run (its --out folder's name) whose PNG figures the tutorial shows, and those figures
FIGURE_MISSION = "odin-pitch-heave"
FIGURES = ("pose.png", "wrench.png", "thrusters.png", "path3d.png", "layout.png")
#: longer outputs are cut to this many lines in the tutorial (the rest is counted)
MAX_LINES = 40

#: where the module's demo run wrote its folder (set by the ``results`` fixture)
DEMO: dict[str, Path] = {}

BLOCK = re.compile(r"```sh\n(.*?)```\n(?:\n```text\n.*?```\n)?", re.S)


def _commands(block: str) -> list[str]:
    return [line.strip() for line in block.splitlines() if line.strip().startswith("geoauv ")]


COMMANDS = [c for block in BLOCK.findall(TUTORIAL.read_text()) for c in _commands(block)]


def _run(command: str, tmp: Path) -> tuple[int, str]:
    args = shlex.split(command)[1:]
    demo_dir = tmp / "demo"
    if args[0] == "demo":
        args = ["demo", "--out", str(demo_dir)]
    elif "--out" in args:
        i = args.index("--out")
        args[i + 1] = str(tmp / Path(args[i + 1]).name)
    old = os.getcwd()
    os.chdir(ROOT)
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
            code = main(args)
    finally:
        os.chdir(old)
    out = buf.getvalue()
    out = out.replace(str(demo_dir), "geoauv-demo").replace(str(tmp), "out")
    out = out.replace(str(ROOT) + os.sep, "")
    return code, out


def _shown(out: str) -> str:
    lines = out.rstrip("\n").splitlines()
    if len(lines) > MAX_LINES:
        lines = lines[:MAX_LINES] + [f"… ({len(lines) - MAX_LINES} more lines)"]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """{command: (exit code, stdout)} for every tutorial command, run in order; then the
    tutorial and its figures regenerated from them."""
    tmp = tmp_path_factory.mktemp("tutorial")
    DEMO["dir"] = tmp / "demo"
    done: dict[str, tuple[int, str]] = {}
    for command in COMMANDS:
        done[command] = _run(command, tmp)

    def block(m: re.Match[str]) -> str:
        cmds = _commands(m.group(1))
        head = f"```sh\n{m.group(1)}```\n"
        if not cmds:
            return head + ("\n" if m.group(0).endswith("```\n\n") else "")
        parts = []
        for c in cmds:
            text = _shown(done[c][1])
            parts.append((f"$ {c}\n" if len(cmds) > 1 else "") + text)
        return head + "\n```text\n" + "".join(parts) + "```\n"

    text = TUTORIAL.read_text()
    new = BLOCK.sub(block, text)
    if new != text:
        TUTORIAL.write_text(new)
    demo = tmp / FIGURE_MISSION
    if demo.is_dir():
        IMAGES.mkdir(parents=True, exist_ok=True)
        for name in FIGURES:
            png = (demo / name).read_bytes()
            target = IMAGES / name
            if not target.is_file() or target.read_bytes() != png:
                target.write_bytes(png)
    return done


def test_tutorial_has_commands():
    assert len(COMMANDS) >= 10
    assert any(c.startswith("geoauv demo") for c in COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
def test_tutorial_command(command, results):
    code, out = results[command]
    assert code == 0, (command, out[-2000:])
    assert out.strip()


def test_tutorial_shows_each_commands_output(results):
    text = TUTORIAL.read_text()
    for m in BLOCK.finditer(text):
        cmds = _commands(m.group(1))
        if not cmds:
            continue
        shown = m.group(0).split("```text\n", 1)[1].rsplit("```", 1)[0]
        for c in cmds:
            assert _shown(results[c][1]) in shown, c
    for name in FIGURES:
        assert f"images/tutorial/{name}" in text, name
        assert (IMAGES / name).read_bytes().startswith(b"\x89PNG"), name


def test_readme_library_example_runs():
    """The README's Python snippet runs as printed."""
    text = (ROOT / "README.md").read_text()
    code = re.search(r"## Library\n\n```python\n(.*?)```", text, re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})


def test_no_round_off_shown(results):
    """No number below its display resolution (geoauv._display) in the tutorial's CLI
    output or on any page of its demo run (issue 21)."""
    bad = [f"{c}: {b}" for c, (_, out) in results.items() for b in below_resolution(out)]
    pages = sorted(DEMO["dir"].rglob("*.html"))
    assert len(pages) >= 8
    for page in pages:
        text = page_text(page.read_text(encoding="utf-8"))
        bad += [f"{page.parent.name}/{page.name}: {b}" for b in below_resolution(text)]
    assert not bad, "\n".join(bad[:20])
