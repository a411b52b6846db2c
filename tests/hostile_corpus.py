"""A corpus of hostile and careless inputs for every geoauv command (issue 14).

:func:`build` writes the files into a folder and returns the cases; ``tests/
test_hostile.py`` runs every command over them.  Each case is ``(name, argv)``: the
command line, which must exit 2 with exactly one diagnostic line on stderr, no
traceback, no warning, and without deleting or changing anything in the folder.

Run as a script to write the corpus somewhere to look at it:
``python tests/hostile_corpus.py /tmp/corpus``.
"""

from __future__ import annotations

import sys
from pathlib import Path

#: A small valid vehicle starting from the ODIN preset; cases override one value.
GOOD_VEHICLE = '[vehicle]\nname = "good"\nbase = "odin"\n'

#: A mission flying ODIN's heave with a coarse step (fast).
GOOD_MISSION = """[mission]
name = "heave"
vehicle = "{vehicle}"
[inputs]
axes = [3, 4, 5]
[goal]
position = [0.0, 0.0, 0.5]
[planner]
time_budget = 1.0
[simulation]
dt = 0.1
{extra}
"""

# ---------------------------------------------------------------------------- vehicles
def _deep(n: int) -> str:
    return "[" * n + "1.0" + "]" * n


def _thrusters(n: int) -> str:
    rows = []
    for k in range(n):
        rows.append(f'[[thrusters]]\nname = "T{k}"\nposition = [{0.01 * k}, 0.0, 0.0]\n'
                    f'direction = [0.0, 0.0, 1.0]\nmin = -10.0\nmax = 10.0\n')
    return "".join(rows)


def vehicle_files() -> dict[str, bytes]:
    """name -> content of a vehicle file that every command must refuse (exit 2)."""
    odin = GOOD_VEHICLE
    text = {
        "mass-1e308": odin + "[rigid_body]\nmass = 1e308\n",
        "mass-41-digits": odin + "[rigid_body]\nmass = " + "9" * 41 + "\n",
        "mass-400-digits": odin + "[rigid_body]\nmass = " + "9" * 400 + "\n",
        "mass-nan": odin + "[rigid_body]\nmass = nan\n",
        "mass-inf": odin + "[rigid_body]\nmass = inf\n",
        "mass-string": odin + '[rigid_body]\nmass = "12 kg"\n',
        "mass-bool": odin + "[rigid_body]\nmass = true\n",
        "mass-negative": odin + "[rigid_body]\nmass = -1.0\n",
        "gravity-1e308": odin + "[environment]\ngravity = 1e308\n",
        "gravity-1e6": odin + "[environment]\ngravity = 1e6\n",
        "density-1e300": odin + "[environment]\ndensity = 1e300\n",
        "inertia-1e308": odin + "[rigid_body]\ninertia = [1e308, 1e308, 1e308]\n",
        "inertia-tiny": odin + "[rigid_body]\ninertia = [1e-12, 1e-12, 1e-12]\n",
        "mass-vs-inertia": odin + "[rigid_body]\nmass = 1e9\nbuoyancy = 1e9\n"
                          "weight = 9.81e9\ninertia = [1e-6, 1e-6, 1e-6]\n",
        "thruster-at-1e308": odin + '[[thrusters]]\nname = "T1"\nposition = [1e308, 0, 0]\n',
        "thruster-limits-1e308": odin + '[[thrusters]]\nname = "T1"\nmin = -1e308\n'
                                 'max = 1e308\n',
        "thruster-direction-zero": odin + '[[thrusters]]\nname = "T1"\n'
                                   'direction = [0, 0, 0]\n',
        "nested-3000": odin + "[rigid_body]\ninertia = " + _deep(3000) + "\n",
        "nested-5000": odin + "[rigid_body]\ninertia = " + _deep(5000) + "\n",
        "nested-40": odin + "[rigid_body]\ninertia = " + _deep(40) + "\n",
        "unknown-key": odin + "[rigid_body]\nmas = 10.0\n",
        "empty": "",
        "not-toml": "this is not TOML = = =\n",
        "base-missing": '[vehicle]\nname = "x"\nbase = "./nowhere.toml"\n',
        "base-self": '[vehicle]\nname = "x"\nbase = "./base-self.toml"\n',
        "base-symlink-loop": '[vehicle]\nname = "x"\nbase = "./loop-a.toml"\n',
        "500-thrusters": '[vehicle]\nname = "many"\n[rigid_body]\nmass = 100.0\n'
                         'inertia = [5.0, 5.0, 5.0]\ncb = [0.0, 0.0, -0.01]\n'
                         'buoyancy = 990.0\n' + _thrusters(500),
    }
    out = {k: v.encode("utf-8") for k, v in text.items()}
    out["latin-1"] = (odin + '# Vehicle des caf\xe9s, d\xe9crit\n').encode("latin-1")
    out["binary"] = bytes(range(256)) * 4
    out["utf-16"] = odin.encode("utf-16")
    out["nul-bytes"] = odin.encode() + b"\x00\x00[rigid_body]\n"
    return out


# ---------------------------------------------------------------------------- missions
def mission_files() -> dict[str, bytes]:
    """name -> content of a mission file that run, plan and montecarlo must refuse."""
    good = "good-local.toml"
    cases = {
        "extra-time-string": '[simulation]\nextra_time = "5"\n',
        "extra-time-negative": "[simulation]\nextra_time = -1.0\n",
        "extra-time-nan": "[simulation]\nextra_time = nan\n",
        "method-bogus": '[simulation]\nmethod = "bogus"\n',
        "method-near-miss": '[simulation]\nmethod = "rk46"\n',    # rk45 is RK45 (any case)
        "dt-zero": "[simulation]\ndt = 0.0\n",
        "dt-tiny": "[simulation]\ndt = 1e-9\n",
        "sample-dt-tiny": "[controls]\nsample_dt = 1e-9\n",
        "actuation-step-tiny": "[actuation]\nstep = 1e-9\n",
        "extra-time-9e5": "[simulation]\nextra_time = 9.0e5\n",
        "max-speed-tiny": "[planner]\nmax_speed = 1e-6\nmax_angular_speed = 1e-6\n",
        "goal-1e308": "[start]\nposition = [0.0, 0.0, 1e308]\n",
        "samples-1e12": "[montecarlo]\nsamples = 1000000000000\n",
        "seed-negative": "[montecarlo]\nseed = -1\n",
        "mc-dt-tiny": "[montecarlo]\ndt = 1e-9\n",
    }
    out: dict[str, bytes] = {}
    for name, extra in cases.items():
        text = GOOD_MISSION.format(vehicle=good, extra="")
        # the [simulation] table is already there: merge the keys under it
        if extra.startswith("[simulation]\n"):
            text = text.replace("dt = 0.1\n", "dt = 0.1\n" + extra.split("\n", 1)[1]
                                if "dt =" not in extra else extra.split("\n", 1)[1])
        elif extra.startswith("[planner]\n"):
            text = text.replace("time_budget = 1.0\n",
                                "time_budget = 1.0\n" + extra.split("\n", 1)[1])
        else:
            text += extra
        out[name] = text.encode()
    out["latin-1"] = (GOOD_MISSION.format(vehicle=good, extra="")
                      + "# caf\xe9\n").encode("latin-1")
    out["nested-3000"] = (GOOD_MISSION.format(vehicle=good, extra="")
                          + "[start]\nposition = " + _deep(3000) + "\n").encode()
    out["vehicle-bad-file"] = GOOD_MISSION.format(vehicle="mass-1e308.toml", extra="").encode()
    out["vehicle-latin-1"] = GOOD_MISSION.format(vehicle="latin-1.toml", extra="").encode()
    out["vehicle-missing"] = GOOD_MISSION.format(vehicle="sub/none", extra="").encode()
    # a flight of 1e6 s: 1e7 steps of 0.1 s, beyond the memory of one flight
    out["segment-1e6-s"] = (GOOD_MISSION.format(vehicle=good, extra="")
                            .replace("[planner]\ntime_budget = 1.0\n", "")
                            .replace("[controls]", "[ignored]")
                            + "[controls]\nsample_dt = 0.5\n[[segments]]\n"
                              "field = [0, 0, 1, 0, 0, 0]\ndisplacement = 0.5\n"
                              "duration = 1e6\n").encode()
    return out


# ---------------------------------------------------------------------------- argv
def argument_cases(d: Path) -> list[tuple[str, list[str]]]:
    """Command lines (over the files written by :func:`build`) that must exit 2."""
    good = str(d / "good.toml")
    mission = str(d / "missions" / "good.toml")
    user = str(d / "user-folder")
    regular = str(d / "user-file.txt")
    cases = [
        ("simulate-duration-1e12", ["simulate", good, "--duration", "1e12"]),
        ("simulate-record-dt-1e-12", ["simulate", good, "--duration", "1",
                                      "--record-dt", "1e-12"]),
        ("simulate-dt-1e-12", ["simulate", good, "--duration", "100", "--dt", "1e-12"]),
        ("simulate-memory-1e6-s", ["simulate", good, "--duration", "1e6", "--record-dt", "1"]),
        ("simulate-duration-nan", ["simulate", good, "--duration", "nan"]),
        ("simulate-duration-negative", ["simulate", good, "--duration=-1"]),
        ("simulate-duration-word", ["simulate", good, "--duration", "ten"]),
        ("simulate-method-bogus", ["simulate", good, "--method", "bogus"]),
        ("simulate-wrench-short", ["simulate", good, "--wrench", "1,2"]),
        ("simulate-wrench-inf", ["simulate", good, "--wrench", "inf,0,0,0,0,0"]),
        ("simulate-schedule-missing", ["simulate", good, "--schedule", str(d / "no.csv")]),
        ("simulate-schedule-dev-zero", ["simulate", good, "--schedule", "/dev/zero"]),
        ("simulate-out-user-file", ["simulate", good, "--duration", "0.1", "--out",
                                    str(d / "user-data.csv")]),
        ("simulate-out-folder", ["simulate", good, "--duration", "0.1", "--out",
                                 str(d / "user-folder.csv")]),
        ("simulate-out-folder-force", ["simulate", good, "--duration", "0.1", "--out",
                                       str(d / "user-folder.csv"), "--force"]),
        ("simulate-out-txt", ["simulate", good, "--duration", "0.1", "--out", regular]),
        ("show-dev-zero", ["show", "/dev/zero"]),
        ("show-folder", ["show", str(d / "user-folder")]),
        ("show-missing", ["show", str(d / "none.toml")]),
        ("show-unknown-preset", ["show", "odn"]),
        ("analyze-axes-bad", ["analyze", good, "--axes", "3,x"]),
        ("analyze-axes-range", ["analyze", good, "--axes", "0,9"]),
        ("plan-goal-nan", ["plan", "--vehicle", good, "--goal", "nan,0,0,0,0,0"]),
        ("plan-goal-short", ["plan", "--vehicle", good, "--goal", "1"]),
        ("plan-goal-1e300", ["plan", "--vehicle", good, "--goal", "1e300,0,0,0,0,0"]),
        ("simulate-start-1e300", ["simulate", good, "--start", "0,0,1e300,0,0,0"]),
        ("plan-both", [ "plan", mission, "--vehicle", good]),
        ("run-out-dot", ["run", mission, "--out", "."]),
        ("run-out-dot-force", ["run", mission, "--out", ".", "--force"]),
        ("run-out-empty", ["run", mission, "--out", ""]),
        ("run-out-user-folder", ["run", mission, "--out", user]),
        ("run-out-regular-file", ["run", mission, "--out", regular]),
        ("run-out-regular-file-force", ["run", mission, "--out", regular, "--force"]),
        ("run-out-parent", ["run", mission, "--out", ".."]),
        ("run-mission-missing", ["run", str(d / "none.toml"), "--out", str(d / "o")]),
        ("run-mission-folder", ["run", user, "--out", str(d / "o")]),
        ("demo-out-user-folder", ["demo", "--out", user]),
        ("demo-out-regular-file", ["demo", "--out", regular]),
        ("montecarlo-samples-1e12", ["montecarlo", mission, "--samples", "1000000000000"]),
        ("montecarlo-samples-zero", ["montecarlo", mission, "--samples", "0"]),
        ("montecarlo-samples-word", ["montecarlo", mission, "--samples", "many"]),
        ("montecarlo-seed-negative", ["montecarlo", mission, "--seed=-1"]),
        ("montecarlo-seed-word", ["montecarlo", mission, "--seed", "x"]),
        ("montecarlo-tolerance-nan", ["montecarlo", mission, "--tolerance", "nan"]),
        ("montecarlo-dt-negative", ["montecarlo", mission, "--dt=-0.1"]),
        ("montecarlo-dt-tiny", ["montecarlo", mission, "--dt", "1e-9"]),
        ("plan-sample-dt-tiny", ["plan", mission, "--sample-dt", "1e-12"]),
        ("plan-sample-dt-nan", ["plan", "--vehicle", good, "--goal", "0,0,1,0,0,0",
                                "--sample-dt", "nan"]),
        ("montecarlo-perturb-bad", ["montecarlo", mission, "--perturb", "mass=normal(0"]),
        ("montecarlo-out-user-folder", ["montecarlo", mission, "--out", user,
                                        "--samples", "2"]),
        ("montecarlo-out-regular-file", ["montecarlo", mission, "--out", regular,
                                         "--samples", "2"]),
        ("montecarlo-out-empty", ["montecarlo", mission, "--out", "", "--samples", "2"]),
        ("simulate-out-lookalike-csv", ["simulate", good, "--duration", "0.1", "--out",
                                        str(d / "lookalike.csv")]),
        ("montecarlo-workers-1e6", ["montecarlo", mission, "--workers", "1000000",
                                    "--samples", "4"]),
        ("montecarlo-scheduler-bogus", ["montecarlo", mission, "--scheduler", "bogus://x",
                                        "--samples", "4"]),
        ("montecarlo-scheduler-empty", ["montecarlo", mission, "--scheduler", "tcp://",
                                        "--samples", "4"]),
        ("show-symlink-loop", ["show", str(d / "loop-a.toml")]),
        ("run-out-corpus-force", ["run", mission, "--out", str(d), "--force"]),
        ("run-out-under-a-file", ["run", mission, "--out", str(d / "user-file.txt" / "o")]),
        ("unknown-command", ["fly", "odin"]),
        ("unknown-option", ["show", "odin", "--colour"]),
    ]
    return cases


def build(d: Path) -> dict[str, list[tuple[str, list[str]]]]:
    """Write the corpus into folder ``d``; returns ``{"vehicles": [...], "missions":
    [...], "arguments": [...]}`` of ``(name, argv)`` cases that must exit 2, plus the
    paths of the vehicle and mission files for commands that take them."""
    d.mkdir(parents=True, exist_ok=True)
    (d / "good.toml").write_text(GOOD_VEHICLE)
    vehicles = []
    for name, content in vehicle_files().items():
        path = d / f"{name}.toml"
        path.write_bytes(content)
        vehicles.append((name, str(path)))
    md = d / "missions"
    md.mkdir(exist_ok=True)
    # a relative path (no .toml needed) resolved against the mission file's folder
    (d / "good-vehicle").write_text(GOOD_VEHICLE)
    (md / "good.toml").write_text(GOOD_MISSION.format(vehicle="../good-vehicle", extra=""))
    # the mission folder holds its own copies of the vehicle files its cases name
    (md / "good-local.toml").write_text(GOOD_VEHICLE)
    for name in ("mass-1e308", "latin-1"):
        (md / f"{name}.toml").write_bytes((d / f"{name}.toml").read_bytes())
    # one mission per bad vehicle file, for the commands that take a mission
    for name, _ in vehicles:
        (d / f"mission-{name}.toml").write_text(
            GOOD_MISSION.format(vehicle=f"{name}.toml", extra=""))
    missions = []
    for name, content in mission_files().items():
        path = md / f"bad-{name}.toml"
        path.write_bytes(content)
        missions.append((name, str(path)))
    user = d / "user-folder"
    user.mkdir(exist_ok=True)
    (user / "thesis.tex").write_text("my thesis, not geoauv's\n")
    (d / "user-folder.csv").mkdir(exist_ok=True)
    (d / "user-folder.csv" / "keep.txt").write_text("mine\n")
    (d / "user-file.txt").write_text("my notes\n")
    (d / "user-data.csv").write_text("a,b\n1,2\n")
    # a user's table that starts like a trajectory geoauv writes (issue 23)
    (d / "lookalike.csv").write_text("t,x,y,z,roll_deg,pitch_deg,yaw_deg,qw,qx,qy,qz,nu1,nu2,"
                                     "nu3,omega1,omega2,omega3,f1,f2,f3,m1,m2,m3\nmy data\n")
    # a vehicle whose base is a loop of symbolic links (issue 23)
    for a, b in (("loop-a.toml", "loop-b.toml"), ("loop-b.toml", "loop-a.toml")):
        if not (d / a).is_symlink():
            (d / a).symlink_to(d / b)
    cases = {
        "vehicles": vehicles,
        "missions": missions,
        "arguments": argument_cases(d),
    }
    return cases


if __name__ == "__main__":  # pragma: no cover
    target = Path(sys.argv[1] if len(sys.argv) > 1 else "hostile-corpus")
    built = build(target)
    print(f"{target}: " + ", ".join(f"{len(v)} {k}" for k, v in built.items()))
