"""What each output folder holds: the names of the files a command writes and their
estimated size, known before any work (no numpy, no plotting), so that the command line
checks the output location (the ``--out`` rule, the free space) before it starts.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..errors import InputError

__all__ = ["DEFAULT_FIGURES", "DEMO_INDEX", "FIGURE_SETS", "MISSION_BYTES", "RUN_BYTES",
           "RUN_FILES", "STUDY_FILES", "demo_files", "example_missions", "run_files",
           "study_bytes"]

#: The PNG figures written by ``figures="none"`` (the default: the report page draws its
#: pose, wrench and thruster charts itself, :mod:`geoauv.report.charts`), ``"essential"``
#: (the pose, the thrusters and the thruster layout: the 3D view of the page shows the
#: path, the verdict names the wrench the inputs cannot give) and ``"all"``.
FIGURE_SETS: dict[str, tuple[str, ...]] = {
    "none": (),
    "essential": ("pose.png", "thrusters.png", "layout.png"),
    "all": ("pose.png", "wrench.png", "thrusters.png", "path3d.png", "layout.png"),
}
#: the default figure set: the report page's charts need no PNG
DEFAULT_FIGURES = "none"

#: Every file a feasible run may write, with ``figures="all"`` (an infeasible one
#: without a trajectory writes the first two only).
RUN_FILES = ("summary.json", "report.html", "planned.csv", "simulated.csv", "thrusters.csv",
             "thrusters.json", "allocation.json", "wrench.png", "pose.png", "thrusters.png",
             "path3d.png", "layout.png")


def run_files(figures: str = DEFAULT_FIGURES) -> tuple[str, ...]:
    """The files a feasible run writes with the figure set ``figures``.

    Parameters
    ----------
    figures : a key of :data:`FIGURE_SETS`.

    Returns
    -------
    tuple of str
        :data:`RUN_FILES` without the PNGs the set leaves out.
    """
    if figures not in FIGURE_SETS:
        raise InputError(f"figures: expected one of {', '.join(FIGURE_SETS)}, "
                         f"found {figures!r}")
    drawn = FIGURE_SETS[figures]
    return tuple(f for f in RUN_FILES if not f.endswith(".png") or f in drawn)

#: bytes: the estimated size of a run's folder (the pose CSVs keep at most about 400
#: rows; the figures and the self-contained report dominate, about 1.5 MB in all), with a
#: margin.
RUN_BYTES = 4 * 2**20

#: The files of a Monte-Carlo study's folder.
STUDY_FILES = ("samples.csv", "montecarlo.json", "report.html")

#: bytes per sample row of samples.csv (about 30 numbers) and the rest of a study folder
MISSION_BYTES = RUN_BYTES
_BYTES_PER_ROW = 30 * 18
_STUDY_BASE = 2 * 2**20

#: The demo's index page.
DEMO_INDEX = "index.html"


def example_missions() -> list[Path]:
    """The mission files shipped with the package, sorted by name.

    Returns
    -------
    list of Path
        The ``geoauv/report/missions/*.toml`` files.
    """
    folder = resources.files("geoauv.report") / "missions"
    with resources.as_file(folder) as path:
        return sorted(Path(path).glob("*.toml"))


def demo_files(missions: list[Path] | None = None,
               figures: str = DEFAULT_FIGURES) -> list[str]:
    """The files the demo writes: the index and one run folder per mission.

    Parameters
    ----------
    missions : the mission files (default :func:`example_missions`).
    figures : the figure set of the runs (:data:`FIGURE_SETS`).

    Returns
    -------
    list of str
        Relative paths.
    """
    paths = example_missions() if missions is None else missions
    return [DEMO_INDEX] + [f"{p.stem}/{name}" for p in paths for name in run_files(figures)]


def study_bytes(samples: int) -> float:
    """The estimated size of a Monte-Carlo study's folder of ``samples`` samples.

    Parameters
    ----------
    samples : the number of samples.

    Returns
    -------
    float
        Bytes.
    """
    return _STUDY_BASE + samples * _BYTES_PER_ROW
