"""Find numbers below their display resolution in text people read (issue 21: "no
number below its resolution is printed anywhere in the demo's pages, the CLI output of
the tutorial, or a Monte-Carlo report").

:func:`below_resolution` returns every number of a text whose magnitude is nonzero but
below the resolution of the unit written after it (:func:`geoauv._display.resolution`:
1e-9 for m, N, s and numbers without a unit, 1e-6 for degrees); :func:`page_text` is
what a browser shows of an HTML page (and its hover texts), without scripts and styles.
"""

from __future__ import annotations

import html
import re

from geoauv._display import DIRECTION_RESOLUTION, resolution

_UNIT = r"(?:°/s|°|deg/s|deg|rad/s|rad|m/s|m|N·m|N|s)(?![\w/])"
NUMBER = re.compile(r"(?<![\w.\-−])([-−]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+−]?\d+)?)(?![\w.])"
                    rf"(\s*{_UNIT})?")


_VECTOR = re.compile(r"[(\[]\s*([-−+\d.eE]+(?:\s*,\s*[-−+\d.eE]+){2,})\s*[)\]]")


def below_resolution(text: str) -> list[str]:
    """The numbers of ``text`` shown although they are round-off, with their context.

    Also a direction (a tuple or list of three or more numbers whose largest magnitude is
    at least 0.5, such as a unit twist field) with a nonzero component below 1e-6 of its
    largest (:data:`geoauv._display.DIRECTION_RESOLUTION`).

    Parameters
    ----------
    text : plain text.

    Returns
    -------
    list of str
        "number unit … context" for each offending number.
    """
    out = []
    for m in NUMBER.finditer(text):
        value = float(m.group(1).replace("−", "-"))
        unit = (m.group(2) or "").strip() or None
        if value != 0.0 and abs(value) < resolution(unit):
            out.append(f"{m.group(0)!r} in …{text[max(0, m.start() - 60):m.end() + 20]}…")
    for m in _VECTOR.finditer(text):
        try:
            values = [float(x.replace("−", "-")) for x in m.group(1).split(",")]
        except ValueError:
            continue
        top = max(abs(v) for v in values)
        if top >= 0.5 and any(0 < abs(v) < DIRECTION_RESOLUTION * top for v in values):
            out.append(f"direction {m.group(0)!r}")
    return out


def page_text(page: str) -> str:
    """The visible text of an HTML page and its hover texts (``title`` attributes).

    Parameters
    ----------
    page : the HTML.

    Returns
    -------
    str
        The text, one element per line.
    """
    body = re.sub(r"<(script|style)\b.*?</\1>", " ", page, flags=re.S | re.I)
    titles = re.findall(r'\btitle="([^"]*)"', body)
    text = re.sub(r"<[^>]+>", "\n", body)
    return html.unescape(text + "\n" + "\n".join(titles))
