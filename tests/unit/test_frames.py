"""ENU <-> NED swaps and the (w, x, y, z) quaternion helpers, checked against scipy's Rotation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from sim.frames import (
    QUAT_IDENTITY,
    enu_to_ned,
    flu_enu_xyzw,
    ned_to_enu,
    quat_conjugate,
    quat_from_euler,
    quat_multiply,
    quat_normalize,
    quat_rotate,
    quat_rotate_inverse,
    quat_to_euler,
)

pytestmark = pytest.mark.unit

finite = st.floats(-1e3, 1e3, allow_nan=False)
vectors = st.tuples(finite, finite, finite)
angles = st.tuples(
    st.floats(-math.pi + 1e-3, math.pi - 1e-3),
    st.floats(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3),
    st.floats(-math.pi + 1e-3, math.pi - 1e-3),
)


def test_enu_east_north_up_becomes_north_east_down():
    assert enu_to_ned((1.0, 2.0, 3.0)) == (2.0, 1.0, -3.0)
    assert ned_to_enu((2.0, 1.0, -3.0)) == (1.0, 2.0, 3.0)


def test_array_conversion_keeps_shape_and_matches_tuples():
    enu = np.arange(24, dtype=float).reshape(2, 4, 3)
    ned = enu_to_ned(enu)
    assert ned.shape == enu.shape
    assert tuple(ned[1, 2]) == enu_to_ned(tuple(enu[1, 2]))
    np.testing.assert_array_equal(ned_to_enu(ned), enu)


def test_array_conversion_rejects_wrong_last_axis():
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        enu_to_ned(np.zeros((4, 2)))


@settings(max_examples=50)
@given(vectors)
def test_enu_ned_round_trip(v):
    assert ned_to_enu(enu_to_ned(v)) == pytest.approx(v)


@settings(max_examples=50)
@given(angles, vectors)
def test_rotation_matches_scipy_zyx(euler, v):
    q = quat_from_euler(*euler)
    expected = Rotation.from_euler("ZYX", [euler[2], euler[1], euler[0]]).apply(v)
    assert quat_rotate(q, v) == pytest.approx(tuple(expected), abs=1e-9 * (1 + max(map(abs, v))))
    x, y, z, w = Rotation.from_euler("ZYX", [euler[2], euler[1], euler[0]]).as_quat()
    assert abs(np.dot(q, (w, x, y, z))) == pytest.approx(1.0)  # same rotation, up to the sign of q


@settings(max_examples=50)
@given(angles)
def test_euler_round_trip(euler):
    assert quat_to_euler(quat_from_euler(*euler)) == pytest.approx(euler, abs=1e-9)


@settings(max_examples=50)
@given(angles, angles, vectors)
def test_product_composes_rotations(e1, e2, v):
    a, b = quat_from_euler(*e1), quat_from_euler(*e2)
    composed = quat_rotate(quat_multiply(a, b), v)
    assert composed == pytest.approx(quat_rotate(a, quat_rotate(b, v)), abs=1e-9 * (1 + max(map(abs, v))))


def test_conjugate_undoes_rotation():
    q = quat_from_euler(0.3, -0.2, 1.1)
    assert quat_multiply(q, quat_conjugate(q)) == pytest.approx(QUAT_IDENTITY, abs=1e-15)


@settings(max_examples=50)
@given(angles, vectors)
def test_inverse_rotation_is_the_conjugates_bit_for_bit(euler, v):
    q = quat_from_euler(*euler)
    assert quat_rotate_inverse(q, v) == quat_rotate(quat_conjugate(q), v)
    assert quat_rotate(q, quat_rotate_inverse(q, v)) == pytest.approx(v, abs=1e-9 * (1 + max(map(abs, v))))


def test_yaw_of_ninety_degrees_turns_north_to_east():
    q = quat_from_euler(0.0, 0.0, math.pi / 2)
    assert quat_rotate(q, (1.0, 0.0, 0.0)) == pytest.approx((0.0, 1.0, 0.0), abs=1e-15)


def test_pitch_at_gimbal_lock_stays_finite():
    roll, pitch, yaw = quat_to_euler(quat_from_euler(0.0, math.pi / 2, 0.0))
    assert pitch == pytest.approx(math.pi / 2)
    assert all(math.isfinite(a) for a in (roll, yaw))


def test_normalize_scales_to_unit_and_refuses_zero():
    assert quat_normalize((2.0, 0.0, 0.0, 0.0)) == (1.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="normalise"):
        quat_normalize((0.0, 0.0, 0.0, 0.0))


NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FLU_TO_FRD = np.diag([1.0, -1.0, -1.0])


@given(st.lists(angles, min_size=1, max_size=8))
def test_flu_enu_attitudes_rotate_as_the_frame_changes_compose(eulers):
    q_wxyz = np.array([quat_from_euler(*euler) for euler in eulers])
    ours = Rotation.from_quat(flu_enu_xyzw(q_wxyz)).as_matrix()
    frd_ned = Rotation.from_quat(q_wxyz[:, [1, 2, 3, 0]]).as_matrix()
    assert np.allclose(ours, NED_TO_ENU @ frd_ned @ FLU_TO_FRD, atol=1e-12)
    assert np.allclose(np.linalg.norm(flu_enu_xyzw(q_wxyz), axis=1), 1.0)


def test_a_level_vehicle_facing_north_faces_enus_y_axis():
    assert np.allclose(flu_enu_xyzw(np.array([QUAT_IDENTITY])), [[0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)]])
