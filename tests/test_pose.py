"""The one Pose type: its round trips, group operations and errors (property tests),
and the one unknown-key check beside it in the base layer."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from geoauv._validate import check_keys, did_you_mean
from geoauv.errors import InputError, MissionError
from geoauv.geometry import se3
from geoauv.geometry.pose import POSE_AXES, Pose
from geoauv.geometry.rotations import rotation_from_quaternion

coord = st.floats(-500.0, 500.0, allow_nan=False)
#: angles away from the ±180° seam and pitch away from ±90° (where ZYX angles are not
#: unique), so that values → pose → values returns the same numbers
angle = st.floats(-179.0, 179.0, allow_nan=False)
pitch = st.floats(-89.0, 89.0, allow_nan=False)
values6 = st.tuples(coord, coord, coord, angle, pitch, angle).map(list)
unit = st.floats(-1.0, 1.0, allow_nan=False)


@st.composite
def poses(draw: st.DrawFn) -> Pose:
    q = np.array([draw(unit) for _ in range(4)])
    assume(np.linalg.norm(q) > 0.1)
    return Pose(rotation_from_quaternion(q), np.array([draw(coord) for _ in range(3)]))


def close(a: Pose, b: Pose, atol: float = 1e-9) -> bool:
    return bool(np.allclose(a.rotation, b.rotation, atol=atol)
                and np.allclose(a.position, b.position, atol=atol * 1e3))


@settings(max_examples=200, deadline=None)
@given(values6)
def test_values_pose_values(v: list[float]) -> None:
    assert np.allclose(Pose.from_values(v).to_values(), v, atol=1e-8)


@settings(max_examples=200, deadline=None)
@given(poses())
def test_pose_values_pose(p: Pose) -> None:
    back = Pose.from_values(p.to_values())
    assert close(back, p, atol=1e-7)
    text = ",".join(repr(x) for x in p.to_values())
    assert close(Pose.from_values(text, "--start"), back, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(poses(), poses(), poses())
def test_compose_inverse(a: Pose, b: Pose, c: Pose) -> None:
    identity = Pose(np.eye(3), np.zeros(3))
    assert close(a.compose(a.inverse()), identity, atol=1e-9)
    assert close(a.inverse().compose(a), identity, atol=1e-9)
    assert close(a.inverse().inverse(), a, atol=1e-12)
    assert close(a.compose(b).inverse(), b.inverse().compose(a.inverse()), atol=1e-9)
    assert close(a.compose(b).compose(c), a.compose(b.compose(c)), atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(poses(), poses())
def test_errors_symmetric(a: Pose, b: Pose) -> None:
    assert a.position_error(b) == pytest.approx(b.position_error(a), abs=1e-12)
    assert a.attitude_error_deg(b) == pytest.approx(b.attitude_error_deg(a), abs=1e-7)
    assert 0.0 <= a.attitude_error_deg(b) <= 180.0 + 1e-9
    assert a.attitude_error_deg(b) == pytest.approx(np.degrees(a.attitude_error(b)))
    assert a.position_error(a) == 0.0
    assert a.attitude_error_deg(a) == pytest.approx(0.0, abs=1e-6)
    # log(a⁻¹ b) = −log(b⁻¹ a) away from the half-turn, where the logarithm is unique
    assume(a.attitude_error_deg(b) < 170.0)
    xi = a.log_error(b)
    assert np.allclose(xi, -b.log_error(a), atol=1e-6)
    assert np.degrees(np.linalg.norm(xi[3:])) == pytest.approx(a.attitude_error_deg(b),
                                                               abs=1e-6)
    r, p = se3.exp(xi)
    assert close(a.compose(Pose(r, p)), b, atol=1e-7)


@settings(max_examples=100, deadline=None)
@given(poses(), poses())
def test_axis_errors(a: Pose, b: Pose) -> None:
    err = a.axis_errors(b)
    assert tuple(err) == POSE_AXES
    assert np.allclose([err["x"], err["y"], err["z"]], b.position - a.position)
    assert all(-180.0 <= err[k] < 180.0 for k in POSE_AXES[3:])


def test_forms_accepted_by_of() -> None:
    p = Pose.from_values([1.0, 2.0, 3.0, 10.0, -20.0, 30.0])
    r, b = p
    assert Pose.of(p) is p
    assert close(Pose.of((r, b)), p)
    assert close(Pose.of("1, 2, 3, 10, -20, 30"), p)
    assert close(Pose.of(np.array([1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0])),
                 Pose(np.eye(3), np.array([1.0, 2.0, 3.0])))
    assert p.pair[0] is p.rotation and p.pair[1] is p.position


@pytest.mark.parametrize("value, field, message", [
    ("1,2,3", "--goal", "--goal: expected 6 comma-separated numbers, found 3"),
    ("1,2,x,0,0,0", "--start", "--start: expected comma-separated numbers"),
    ("1,2,1e12,0,0,0", "--start", "--start: expected numbers of magnitude at most"),
    ([1.0, 2.0], "goal", r"goal: expected an array of shape \(6,\)"),
    ([0, 0, 0, 0, float("nan"), 0], "start", "start: expected finite numbers"),
    ("nan,0,0,0,0,0", "start", "start: expected finite numbers"),
    ((np.eye(2), np.zeros(3)), "goal", r"goal.rotation: expected an array of shape \(3, 3\)"),
    ((np.eye(3), [0, 0]), "goal", r"goal.position: expected an array of shape \(3,\)"),
    ([0, 0, 0, 0, 0, 0, 0], "goal", "goal: expected x, y, z, qw, qx, qy, qz with a nonzero"),
    ({"x": 1}, "goal", "goal: expected an array of shape"),
])
def test_bad_values_name_the_field(value: object, field: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        Pose.of(value, field)


def test_check_keys() -> None:
    check_keys({"position": 1}, ("position", "euler_deg"), "goal")
    with pytest.raises(InputError, match=r"goal.postion: expected one of position, "
                                         r"euler_deg \(did you mean 'position'\?\), "
                                         r"found unknown key 'postion'"):
        check_keys({"postion": 1}, ("position", "euler_deg"), "goal")

    def mission_fail(field: str, expected: str, found: str) -> None:
        raise MissionError(f"m.toml: {field}: expected {expected}, found {found}")

    with pytest.raises(MissionError, match="m.toml: zz: expected a known key, found "
                                           "unknown key 'zz'"):
        check_keys({"zz": 1}, ("vehicle",), "", expected="a known key", fail_with=mission_fail)
    assert did_you_mean("rk45", ("rkmk4", "RK45")) == " (did you mean 'RK45'?)"
    assert did_you_mean("rkmk", ("rkmk4", "RK45")) == " (did you mean 'rkmk4'?)"
    assert did_you_mean("zzz", ("rkmk4",)) == ""
    assert did_you_mean(3, ("rkmk4",)) == ""
