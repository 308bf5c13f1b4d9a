"""Bad input: every single call raises an exception that names the argument; batch calls
never raise for a bad frame."""

from __future__ import annotations

import math

import numpy as np
import pytest

import relalt

K = relalt.Intrinsics(800, 800, 320, 240)
C = relalt.camera_from_ned(0, 0, 0.3, 0, math.pi / 2)
PX = np.array([[300.0, 200.0], [340.0, 260.0]])


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(pixels=[[1, 2]]), ValueError, r"pixels must have shape \(2, 2\)"),
        (dict(pixels=[[np.nan, 2], [3, 4]]), ValueError, "pixels contains NaN"),
        (dict(pixels="abc"), TypeError, "pixels"),
        (dict(pixels=np.array([[1 + 1j, 2], [3, 4]])), TypeError, "pixels"),
        (dict(pixels=None), TypeError, "pixels"),
        (dict(C_cv=np.eye(3) * 2), ValueError, "C_cv is not a rotation"),
        (dict(C_cv=np.diag([1.0, 1.0, -1.0])), ValueError, "C_cv is not a rotation"),
        (dict(C_cv=np.eye(2)), ValueError, r"C_cv must have shape \(3, 3\)"),
        (dict(C_cv=np.full((3, 3), np.inf)), ValueError, "C_cv contains NaN"),
        (dict(length=0.0), ValueError, "length must be > 0"),
        (dict(length=-1), ValueError, "length must be > 0"),
        (dict(length=float("nan")), ValueError, "length must be finite"),
        (dict(length="1"), TypeError, "length"),
        (dict(camera_ned=(0, 0)), ValueError, "camera_ned"),
        (dict(camera_ned=(0, 0, np.inf)), ValueError, "camera_ned"),
        (dict(plane_normal_ned=(0, 0, 0)), ValueError, "plane_normal_ned"),
    ],
)
def test_estimate_bad_arguments(kwargs, exc, match):
    args = dict(pixels=PX, intrinsics=K, C_cv=C, length=1.0)
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        relalt.estimate(**args)
    # The process keeps working.
    assert relalt.estimate(PX, K, C, 1.0).status == relalt.Status.ok


@pytest.mark.parametrize(
    "pixels, C_cv, status",
    [
        ([[300, 200], [300, 200]], C, relalt.Status.coincident_points),
        ([[300, 100], [340, 400]], relalt.camera_from_ned(0, 0, 0, 0, 0), relalt.Status.ray_above_horizon),
    ],
)
def test_geometry_errors_carry_status(pixels, C_cv, status):
    with pytest.raises(relalt.GeometryError) as info:
        relalt.estimate(pixels, K, C_cv, 1.0)
    assert info.value.status == status
    assert isinstance(info.value, ValueError)
    assert status.name in str(info.value)


def test_undistort_failure_is_a_geometry_error():
    barrel = relalt.Intrinsics(500, 500, 320, 240, (-0.4, 0, 0, 0, 0))
    with pytest.raises(relalt.GeometryError) as info:
        relalt.estimate([[1e5, 1e5], [300, 200]], barrel, C, 1.0)
    assert info.value.status == relalt.Status.undistort_failed


@pytest.mark.parametrize(
    "args, match",
    [
        ((0, 800, 320, 240), "fx must be > 0"),
        ((800, -1, 320, 240), "fy must be > 0"),
        ((800, 800, np.nan, 240), "cx must be finite"),
        ((800, 800, 320, "a"), "cy"),
        ((800, 800, 320, 240, (1, 2, 3)), "distortion"),
        ((800, 800, 320, 240, (0, 0, 0, 0, np.inf)), "distortion"),
    ],
)
def test_intrinsics_bad_arguments(args, match):
    with pytest.raises((ValueError, TypeError), match=match):
        relalt.Intrinsics(*args)


def test_batch_never_raises_for_bad_frames():
    px = np.tile(PX, (6, 1, 1))
    px[1, 0, 0] = np.nan
    px[2, 1] = px[2, 0]
    Cs = np.tile(C, (6, 1, 1))
    Cs[3] *= 2
    L = np.array([1.0, 1.0, 1.0, 1.0, -1.0, np.inf])
    b = relalt.estimate_batch(px, K, Cs, L)
    S = relalt.Status
    assert list(b.status) == [S.ok, S.non_finite_input, S.coincident_points, S.bad_rotation, S.bad_length,
                              S.non_finite_input]
    assert np.isnan(b.altitude[1:]).all() and np.isfinite(b.altitude[0])
    assert np.isnan(b.points_ned[1:]).all()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(pixels=np.zeros((3, 2))), r"pixels must have shape \(N, 2, 2\)"),
        (dict(C_cv=np.zeros((2, 3, 3))), r"C_cv must have shape \(4, 3, 3\)"),
        (dict(length=np.ones(3)), r"length must have shape \(4,\)"),
        (dict(camera_ned=np.zeros((4, 2))), r"camera_ned must have shape \(4, 3\)"),
        (dict(pixels=np.zeros((4, 2, 2), dtype=object)), "pixels"),
    ],
)
def test_batch_bad_shapes(kwargs, match):
    args = dict(pixels=np.tile(PX, (4, 1, 1)), intrinsics=K, C_cv=np.tile(C, (4, 1, 1)), length=1.0)
    args.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=match):
        relalt.estimate_batch(**args)


def test_non_contiguous_input_is_read_correctly():
    big = np.zeros((4, 4))
    big[::2, ::2] = PX  # a strided view holding the pixels
    view = big[::2, ::2]
    assert not view.flags.c_contiguous
    assert relalt.estimate(view, K, C, 1.0).altitude == relalt.estimate(PX, K, C, 1.0).altitude
    Ct = np.asfortranarray(C)
    assert relalt.estimate(PX, K, Ct, 1.0).altitude == relalt.estimate(PX, K, C, 1.0).altitude
    pxs = np.tile(PX, (5, 1, 1)).transpose(0, 2, 1).copy().transpose(0, 2, 1)  # non-contiguous batch
    assert not pxs.flags.c_contiguous
    np.testing.assert_array_equal(relalt.estimate_batch(pxs, K, C, 1.0).altitude,
                                  relalt.estimate_batch(np.ascontiguousarray(pxs), K, C, 1.0).altitude)


def test_frame_builders_reject_bad_numbers():
    with pytest.raises(ValueError, match="pitch"):
        relalt.body_from_ned(0, np.nan, 0)
    with pytest.raises(TypeError, match="yaw"):
        relalt.body_from_ned(0, 0, "north")
    with pytest.raises(ValueError, match="non-zero"):
        relalt.body_from_ned_quaternion(0, 0, 0, 0)
    with pytest.raises(ValueError, match="mount"):
        relalt.camera_from_gimbal("sideways")
    with pytest.raises(ValueError, match="altitude must be > 0"):
        relalt.localize_flat([1, 2], K, C, 0.0)
