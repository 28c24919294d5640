"""MVN frames, units and joint signs -> cohand's world frame and joint columns."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from experiment.sensors.mvn_mapping import (
    MissingItemError,
    MvnMapping,
    RigidTransform,
    quat_multiply,
)
from experiment.sensors.mvn_protocol import JointItems, PoseItems

SQRT_HALF = math.sqrt(0.5)
YAW90 = (SQRT_HALF, 0.0, 0.0, SQRT_HALF)  # 90° about z


def pose_items(head: tuple, hand: tuple, head_q=(1.0, 0, 0, 0), hand_q=(1.0, 0, 0, 0)) -> PoseItems:
    ids = np.array([1, 7, 11])
    pos = np.array([[0.0, 0.0, 0.0], head, hand], dtype=float)
    quat = np.array([[1.0, 0, 0, 0], head_q, hand_q], dtype=float)
    return PoseItems(ids, pos, quat)


def test_identity_mapping_passes_the_head_and_hand_through() -> None:
    row = MvnMapping().map_pose(pose_items((1.0, 0.2, 0.5), (0.8, 0.3, 0.1), head_q=YAW90))
    np.testing.assert_allclose(row[0:3], [1.0, 0.2, 0.5])
    np.testing.assert_allclose(row[3:7], YAW90)
    np.testing.assert_allclose(row[7:10], [0.8, 0.3, 0.1])
    np.testing.assert_allclose(row[10:14], [1.0, 0.0, 0.0, 0.0])


def test_centimetres_calibration_and_head_centre_offset() -> None:
    # MVN in cm, Xsens frame turned 90° about z from the world, origin at (2, 0, 0.1) m:
    # head (100, 0, 50) cm -> (1.0, 0, 0.5) m -> R_z(90°)(1, 0, 0.5) = (0, 1, 0.5) -> + t =
    # (2, 1, 0.6); head orientation identity in Xsens -> yaw 90° in the world; the head centre
    # 0.1 m ahead of the segment origin in the head frame: R_world(head) (0.1, 0, 0) =
    # (0, 0.1, 0) -> (2, 1.1, 0.6).
    m = MvnMapping(
        position_unit=0.01,
        calibration=RigidTransform(YAW90, (2.0, 0.0, 0.1)),
        head_centre_offset=(0.1, 0.0, 0.0),
    )
    row = m.map_pose(pose_items((100.0, 0.0, 50.0), (0.0, 0.0, 0.0)))
    np.testing.assert_allclose(row[0:3], [2.0, 1.1, 0.6], atol=1e-12)
    np.testing.assert_allclose(row[3:7], YAW90, atol=1e-12)
    np.testing.assert_allclose(row[7:10], [2.0, 0.0, 0.1], atol=1e-12)


def test_joint_columns_and_default_signs() -> None:
    # jRightElbow (x, y, z) = (0.05, 0.3, 1.2) rad: flexion = +z = 1.2, pronation_supination =
    # -y = -0.3 (MVN/ISB pronation +0.3 is cohand's -0.3); jRightWrist (0.2, 0.1, -0.4):
    # flexion_extension = +z = -0.4 (extension), radial_ulnar = +x = 0.2 (ulnar).
    items = JointItems(
        np.array([256 * 8, 256 * 9, 256 * 10]),
        np.array([256 * 9, 256 * 10, 256 * 11]),
        np.array([[9.0, 9.0, 9.0], [0.05, 0.3, 1.2], [0.2, 0.1, -0.4]]),
    )
    np.testing.assert_allclose(MvnMapping().map_joints(items), [1.2, -0.3, -0.4, 0.2])
    flipped = MvnMapping(elbow_rotation_sign=1.0, wrist_deviation_sign=-1.0)
    np.testing.assert_allclose(flipped.map_joints(items), [1.2, 0.3, -0.4, -0.2])


def test_missing_segments_and_joints() -> None:
    with pytest.raises(MissingItemError):
        MvnMapping().map_pose(
            PoseItems(np.array([7]), np.zeros((1, 3)), np.array([[1.0, 0, 0, 0]]))
        )
    with pytest.raises(MissingItemError):
        MvnMapping().map_joints(
            JointItems(np.array([256 * 9]), np.array([256 * 10]), np.zeros((1, 3)))
        )


def test_bad_settings_name_the_field() -> None:
    with pytest.raises(ValueError, match=r"^position_unit"):
        MvnMapping(position_unit=0.0)
    with pytest.raises(ValueError, match=r"^elbow_rotation_sign"):
        MvnMapping(elbow_rotation_sign=0.5)
    with pytest.raises(ValueError, match=r"^head_segment"):
        MvnMapping(head_segment=0)
    with pytest.raises(ValueError, match=r"^rotation"):
        RigidTransform((0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"^translation"):
        RigidTransform(translation=(0.0, math.nan, 0.0))


def test_mapping_dict_round_trip() -> None:
    m = MvnMapping(
        position_unit=0.01,
        calibration=RigidTransform(YAW90, (1.0, 2.0, 3.0)),
        head_centre_offset=(0.0, 0.0, 0.08),
        wrist_flexion_sign=-1.0,
    )
    assert MvnMapping.from_dict(m.to_dict()) == m
    with pytest.raises(ValueError, match=r"^colour"):
        MvnMapping.from_dict({"colour": 1})


unit = st.floats(-1.0, 1.0, allow_nan=False)
quats = st.tuples(unit, unit, unit, unit).filter(lambda q: sum(c * c for c in q) > 0.1)
points = st.tuples(*(st.floats(-3.0, 3.0, allow_nan=False),) * 3)


@settings(max_examples=60, deadline=None)
@given(q=quats, t=points, head=points, hand=points, hq=quats, wq=quats, off=points)
def test_unmap_then_map_is_the_identity(q, t, head, hand, hq, wq, off) -> None:
    m = MvnMapping(position_unit=0.01, calibration=RigidTransform(q, t), head_centre_offset=off)
    hq_n = np.asarray(hq) / np.linalg.norm(hq)
    wq_n = np.asarray(wq) / np.linalg.norm(wq)
    hp, hqx, wp, wqx = m.unmap_pose(head, hq_n, hand, wq_n)
    row = m.map_pose(pose_items(tuple(hp), tuple(wp), tuple(hqx), tuple(wqx)))
    np.testing.assert_allclose(row[0:3], head, atol=1e-9)
    np.testing.assert_allclose(row[7:10], hand, atol=1e-9)
    # a quaternion and its negative are the same rotation
    for got, want in ((row[3:7], hq_n), (row[10:14], wq_n)):
        assert min(np.abs(got - want).max(), np.abs(got + want).max()) < 1e-9


@settings(max_examples=60, deadline=None)
@given(angles=st.lists(st.floats(-2.0, 2.0, allow_nan=False), min_size=4, max_size=4))
def test_unmap_joints_then_map_is_the_identity(angles: list[float]) -> None:
    m = MvnMapping(elbow_flexion_sign=-1.0)
    items = m.unmap_joints(angles[:2], angles[2:])
    np.testing.assert_allclose(m.map_joints(items), angles, atol=1e-12)


def test_quaternion_product_composes_rotations() -> None:
    # two 90° yaws make a 180° yaw: (0, 0, 0, 1)
    np.testing.assert_allclose(quat_multiply(YAW90, YAW90), [0.0, 0.0, 0.0, 1.0], atol=1e-12)
    inv = RigidTransform(YAW90, (1.0, 0.0, 0.0)).inverse()
    # inverse of p' = R p + t: p = R^T (p' − t); (1, 1, 0) -> R_z(−90°)(0, 1, 0) = (1, 0, 0)
    np.testing.assert_allclose(inv.apply_points([1.0, 1.0, 0.0]), [1.0, 0.0, 0.0], atol=1e-12)
