"""The bad-input matrix of docs/robustness.md, Python side: every argument of every function.

* NaN, +Inf, -Inf in every numeric argument (every element of an array argument's first, middle
  and last position), wrong types (str, None, complex, bytes, sequences for scalars), wrong
  shapes, wrong dtypes (complex, object, str, datetime, masked arrays): an exception whose message
  names the argument, and the process keeps working afterwards;
* every memory layout (Fortran order, strided and reversed views, zero strides, big-endian,
  float32, integers, read-only, lists, numpy scalars) works and gives exactly the same result as a
  C-contiguous float64 array: never misread;
* batch calls put a bad frame's status in the status array instead of raising.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Dict, List, Tuple

import numpy as np
import pytest

import relalt

S = relalt.Status
K = relalt.Intrinsics(800, 810, 320, 240, (-0.1, 0.02, 1e-4, -2e-4, 0.001))
C = relalt.camera_from_ned(0.02, -0.03, 0.3, 0, math.pi / 2)
C_BV = relalt.body_from_ned(0.05, -0.1, 1.2)
C_GB = relalt.gimbal_from_body(0.2, 1.1)
PX = np.array([[300.0, 200.0], [340.0, 260.0]])
BEARINGS = np.array([[-0.05, 0.02, 1.0], [0.04, -0.03, 1.0]])
N = 4


def still_works() -> None:
    """The process keeps working after a bad call."""
    assert relalt.estimate(PX, K, C, 1.5).status == S.ok


# ---- the functions, their arguments and defaults ------------------------------------------------

# name -> (callable, default keyword arguments, {array argument: kind}, [scalar arguments])
# kinds: "array" (check_finite), "rotation" (orthonormal within 1e-6), "matrix" (any 3×3).
FUNCTIONS: Dict[str, Tuple[Callable[..., Any], Dict[str, Any], Dict[str, str], List[str]]] = {
    "estimate": (
        relalt.estimate,
        dict(pixels=PX, intrinsics=K, C_cv=C, length=1.5, camera_ned=np.array([10.0, -5.0, -60.0]),
             plane_normal_ned=np.array([0.0, 0.0, 1.0])),
        dict(pixels="array", C_cv="rotation", camera_ned="array", plane_normal_ned="array"),
        ["length"],
    ),
    "estimate_from_bearings": (
        relalt.estimate_from_bearings,
        dict(bearings=BEARINGS, C_cv=C, length=1.5, camera_ned=np.array([10.0, -5.0, -60.0]),
             plane_normal_ned=np.array([0.0, 0.0, 1.0])),
        dict(bearings="array", C_cv="rotation", camera_ned="array", plane_normal_ned="array"),
        ["length"],
    ),
    "localize_flat": (
        relalt.localize_flat,
        dict(pixel=PX[0], intrinsics=K, C_cv=C, altitude=60.0, camera_ned=np.array([10.0, -5.0, -60.0]),
             plane_normal_ned=np.array([0.0, 0.0, 1.0])),
        dict(pixel="array", C_cv="rotation", camera_ned="array", plane_normal_ned="array"),
        ["altitude"],
    ),
    "velocity_from_fixes": (
        relalt.velocity_from_fixes,
        dict(p0_ned=np.array([1.0, 2.0, 3.0]), t0=10.0, p1_ned=np.array([2.0, 0.0, 3.0]), t1=12.0),
        dict(p0_ned="array", p1_ned="array"),
        ["t0", "t1"],
    ),
    "ground_elevation": (relalt.ground_elevation, dict(camera_altitude=312.5, altitude=45.0), {},
                         ["camera_altitude", "altitude"]),
    "paper_altitude": (
        relalt.paper_altitude,
        dict(s=np.array([-40.0, 16.0, 800.0]), t=np.array([32.0, -24.0, 800.0]),
             C_cv=relalt.camera_from_ned(0, 0, -2.0, 0, math.pi / 2), f=800.0, length=1.5),
        dict(s="array", t="array", C_cv="matrix"),
        ["f", "length"],
    ),
    "Intrinsics": (
        relalt.Intrinsics,
        dict(fx=800.0, fy=810.0, cx=320.0, cy=240.0, distortion=np.array([-0.1, 0.02, 1e-4, -2e-4, 0.001])),
        dict(distortion="array"),
        ["fx", "fy", "cx", "cy"],
    ),
    "Intrinsics.project": (lambda points_camera: K.project(points_camera),
                           dict(points_camera=np.array([0.3, -0.2, 2.0])), dict(points_camera="array"), []),
    "Intrinsics.unproject": (lambda pixels: K.unproject(pixels), dict(pixels=np.array([100.0, 300.0])),
                             dict(pixels="array"), []),
    "body_from_ned": (relalt.body_from_ned, dict(roll=0.1, pitch=-0.2, yaw=1.0), {}, ["roll", "pitch", "yaw"]),
    "body_from_ned_quaternion": (relalt.body_from_ned_quaternion, dict(w=0.9, x=0.1, y=-0.2, z=0.3), {},
                                 ["w", "x", "y", "z"]),
    "gimbal_from_body": (relalt.gimbal_from_body, dict(azimuth=0.2, elevation=1.1), {}, ["azimuth", "elevation"]),
    "camera_from_ned": (relalt.camera_from_ned, dict(roll=0.1, pitch=-0.2, yaw=1.0, azimuth=0.2, elevation=1.1),
                        {}, ["roll", "pitch", "yaw", "azimuth", "elevation"]),
    "camera_position": (
        relalt.camera_position,
        dict(uav_ned=np.array([10.0, 20.0, -30.0]), C_bv=C_BV, lever_arm_body=np.array([0.1, 0.0, 0.2]),
             C_gb=C_GB, offset_gimbal=np.array([0.05, 0.0, 0.0])),
        dict(uav_ned="array", C_bv="rotation", lever_arm_body="array", C_gb="rotation", offset_gimbal="array"),
        [],
    ),
    "estimate_batch": (
        relalt.estimate_batch,
        dict(pixels=np.tile(PX, (N, 1, 1)), intrinsics=K, C_cv=np.tile(C, (N, 1, 1)), length=np.full(N, 1.5),
             camera_ned=np.tile([10.0, -5.0, -60.0], (N, 1)), plane_normal_ned=np.array([0.0, 0.0, 1.0])),
        dict(pixels="batch", C_cv="batch", length="batch", camera_ned="batch", plane_normal_ned="array"),
        [],
    ),
}


def call(fn: str, **override: Any) -> Any:
    f, defaults, _, _ = FUNCTIONS[fn]
    kwargs = dict(defaults)
    kwargs.update(override)
    return f(**kwargs)


def as_tuple(r: Any) -> Tuple[np.ndarray, ...]:
    """A result as comparable arrays (NaN-aware equality through assert_array_equal)."""
    if isinstance(r, (relalt.Estimate, relalt.BatchEstimate)):
        return tuple(np.asarray(x, dtype=float) for x in
                     (r.status, r.altitude, r.depths, r.points_ned, r.centroid_ned))
    if isinstance(r, relalt.Intrinsics):
        return (np.array([r.fx, r.fy, r.cx, r.cy]), np.array(r.distortion))
    return (np.asarray(r, dtype=float),)


def assert_same(a: Any, b: Any) -> None:
    for x, y in zip(as_tuple(a), as_tuple(b)):
        np.testing.assert_array_equal(x, y)


# ---- 1. non-finite numbers in every numeric argument --------------------------------------------

def _nonfinite_cases():
    for fn, (_, defaults, arrays, scalars) in FUNCTIONS.items():
        if fn == "estimate_batch":
            continue  # per-frame statuses: see below
        for name in scalars:
            for v, tag in ((math.nan, "nan"), (math.inf, "inf"), (-math.inf, "neg_inf"), (np.float64("nan"), "np_nan")):
                yield pytest.param(fn, name, None, v, id=f"{fn}-{name}-{tag}")
        for name in arrays:
            a = np.asarray(defaults[name], dtype=float)
            for pos, v, tag in ((0, math.nan, "nan_first"), (a.size // 2, math.inf, "inf_middle"),
                                (a.size - 1, -math.inf, "neg_inf_last")):
                yield pytest.param(fn, name, pos, v, id=f"{fn}-{name}-{tag}")


@pytest.mark.parametrize("fn, name, pos, value", list(_nonfinite_cases()))
def test_non_finite_raises_naming_the_argument(fn, name, pos, value):
    _, defaults, _, _ = FUNCTIONS[fn]
    if pos is None:
        bad = value
        match = rf"{name} must be finite"
    else:
        bad = np.array(defaults[name], dtype=float)
        bad.flat[pos] = value  # (the defaults may be Fortran-ordered: reshape would copy)
        match = rf"{name} contains NaN or Inf"
    with pytest.raises(ValueError, match=match):
        call(fn, **{name: bad})
    still_works()


def test_non_finite_in_batched_projection_gives_nan_rows():
    # A (N, 3) / (N, 2) array is a batch: a bad row is NaN, the others are unaffected.
    pts = np.array([[0.3, -0.2, 2.0], [np.nan, 0, 1], [0.1, 0.1, -1.0], [0.0, 0.0, 1.0]])
    uv = K.project(pts)
    assert np.isnan(uv[1]).all() and np.isnan(uv[2]).all() and np.isfinite(uv[[0, 3]]).all()
    b = K.unproject(np.array([[100.0, 300.0], [np.inf, 0.0], [1e300, 1e300], [320.0, 240.0]]))
    assert np.isnan(b[1]).all() and np.isnan(b[2]).all() and np.isfinite(b[[0, 3]]).all()
    still_works()


# ---- 2. wrong types, shapes, dtypes ---------------------------------------------------------------

def _bad_shapes(a: np.ndarray) -> List[Tuple[str, np.ndarray]]:
    out = [("scalar", np.array(1.0)), ("extra_dim", a[None]), ("empty", np.zeros((0,)))]
    short = list(a.shape)
    short[-1] -= 1
    out.append(("short", np.zeros(short)))
    long = list(a.shape)
    long[-1] += 1
    out.append(("long", np.zeros(long)))
    if a.ndim > 1:
        out.append(("flattened", a.reshape(-1)))
    return out


def _type_cases():
    for fn, (_, defaults, arrays, scalars) in FUNCTIONS.items():
        for name in scalars:
            for bad, tag, exc in (("1.0", "str", TypeError), (None, "none", TypeError), (1 + 2j, "complex", TypeError),
                                  (b"1", "bytes", TypeError), ([1.0, 2.0], "list", TypeError),
                                  (object(), "object", TypeError), (10 ** 400, "huge_int", ValueError)):
                yield pytest.param(fn, name, bad, exc, name, id=f"{fn}-{name}-{tag}")
        for name, kind in arrays.items():
            if kind == "batch":
                continue
            a = np.asarray(defaults[name], dtype=float)
            if fn.startswith("Intrinsics."):
                shapes = [("scalar", np.array(1.0)), ("short", np.zeros(a.size - 1)),
                          ("long", np.zeros(a.size + 1)), ("3d", np.zeros((2, 2, a.size)))]
            elif fn == "Intrinsics":
                shapes = [("scalar", np.array(1.0)), ("three", np.zeros(3)), ("six", np.zeros(6)),
                          ("3d", np.zeros((1, 1, 5)))]
            else:
                shapes = _bad_shapes(a)
            for tag, bad in shapes:
                yield pytest.param(fn, name, bad, ValueError, rf"{name} must (have shape|hold)", id=f"{fn}-{name}-shape_{tag}")
            masked = np.ma.masked_array(a, mask=np.zeros(a.shape, bool))
            for bad, tag in (("abc", "str"), (b"abc", "bytes"), (a.astype(complex), "complex_dtype"),
                             (a.astype(object).astype(str), "str_dtype"), (np.array([object()] * a.size).reshape(a.shape), "object_dtype"),
                             (np.zeros(a.shape, dtype="datetime64[s]"), "datetime_dtype"), (masked, "masked")):
                yield pytest.param(fn, name, bad, TypeError, name, id=f"{fn}-{name}-{tag}")
            if not (fn == "camera_position" and name in ("C_gb", "offset_gimbal")):
                yield pytest.param(fn, name, None, TypeError, name, id=f"{fn}-{name}-none")


@pytest.mark.parametrize("fn, name, bad, exc, match", list(_type_cases()))
def test_wrong_type_shape_dtype_raises_naming_the_argument(fn, name, bad, exc, match):
    with pytest.raises(exc, match=match):
        call(fn, **{name: bad})
    still_works()


@pytest.mark.parametrize("fn", ["estimate", "estimate_batch", "localize_flat"])
@pytest.mark.parametrize("bad", [None, "K", 800.0, (800, 800, 320, 240)], ids=["none", "str", "float", "tuple"])
def test_intrinsics_argument_must_be_intrinsics(fn, bad):
    with pytest.raises(TypeError, match="intrinsics"):
        call(fn, intrinsics=bad)
    still_works()


@pytest.mark.parametrize("fn, kwargs", [("camera_from_gimbal", {}), ("camera_from_ned", dict(roll=0, pitch=0, yaw=0, azimuth=0, elevation=0))])
@pytest.mark.parametrize("bad, exc", [("sideways", ValueError), (5, TypeError), (None, TypeError)], ids=["unknown", "int", "none"])
def test_mount_argument(fn, kwargs, bad, exc):
    with pytest.raises(exc, match="mount"):
        getattr(relalt, fn)(mount=bad, **kwargs)
    still_works()


@pytest.mark.parametrize("bad", [99, "ok", None, 1.5], ids=["int", "str", "none", "float"])
def test_describe_argument(bad):
    with pytest.raises(TypeError, match="status"):
        relalt.describe(bad)
    assert "success" in relalt.describe(S.ok)


# ---- 3. invalid values ------------------------------------------------------------------------

NOT_ROTATIONS = {
    "scaled_beyond_1e-6": lambda R: R * (1 + 1e-6),
    "entry_off_by_2e-6": lambda R: R + np.array([[0, 0, 0], [0, 0, 2e-6], [0, 0, 0]]),
    "reflection": lambda R: R @ np.diag([1.0, 1.0, -1.0]),
    "negated": lambda R: -R,
    "zero": lambda R: np.zeros((3, 3)),
    "scaled_by_2": lambda R: 2 * R,
    "shear": lambda R: R + 1e-3 * np.triu(np.ones((3, 3)), 1),
}


def _rotation_cases():
    for fn, (_, defaults, arrays, _) in FUNCTIONS.items():
        for name, kind in arrays.items():
            if kind == "rotation":
                for tag, f in NOT_ROTATIONS.items():
                    yield pytest.param(fn, name, tag, id=f"{fn}-{name}-{tag}")


@pytest.mark.parametrize("fn, name, tag", list(_rotation_cases()))
def test_not_a_rotation_is_rejected_beyond_1e_6(fn, name, tag):
    R = FUNCTIONS[fn][1][name]
    with pytest.raises(ValueError, match=rf"{name} is not a rotation matrix"):
        call(fn, **{name: NOT_ROTATIONS[tag](R)})
    still_works()


@pytest.mark.parametrize("fn, name", [("estimate", "C_cv"), ("localize_flat", "C_cv"),
                                      ("estimate_from_bearings", "C_cv"), ("camera_position", "C_bv"),
                                      ("camera_position", "C_gb")])
def test_rotation_within_tolerance_is_accepted(fn, name):
    R = FUNCTIONS[fn][1][name]
    call(fn, **{name: R * (1 + 1e-7)})
    call(fn, **{name: R + np.array([[0, 0, 0], [0, 0, 4e-7], [0, 0, 0]])})


@pytest.mark.parametrize(
    "fn, kwargs, match",
    [
        ("estimate", dict(length=0.0), "length must be > 0"),
        ("estimate", dict(length=-0.0), "length must be > 0"),
        ("estimate", dict(length=-2.0), "length must be > 0"),
        ("estimate_from_bearings", dict(length=0.0), "length must be > 0"),
        ("estimate_from_bearings", dict(length=-1e300), "length must be > 0"),
        ("localize_flat", dict(altitude=0.0), "altitude must be > 0"),
        ("localize_flat", dict(altitude=-5.0), "altitude must be > 0"),
        ("Intrinsics", dict(fx=0.0), "fx must be > 0"),
        ("Intrinsics", dict(fx=-800.0), "fx must be > 0"),
        ("Intrinsics", dict(fy=0.0), "fy must be > 0"),
        ("Intrinsics", dict(fy=-1.0), "fy must be > 0"),
        ("Intrinsics", dict(fx=-0.0), "fx must be > 0"),
        ("estimate", dict(plane_normal_ned=np.zeros(3)), "plane_normal_ned must be non-zero"),
        ("estimate_from_bearings", dict(plane_normal_ned=np.zeros(3)), "plane_normal_ned must be non-zero"),
        ("localize_flat", dict(plane_normal_ned=np.zeros(3)), "plane_normal_ned must be non-zero"),
        ("estimate_batch", dict(plane_normal_ned=np.zeros(3)), "plane_normal_ned must be non-zero"),
        ("velocity_from_fixes", dict(t1=10.0), "t1 must be later than t0"),
        ("velocity_from_fixes", dict(t1=9.0), "t1 must be later than t0"),
        ("velocity_from_fixes", dict(t0=0.0, t1=-0.0), "t1 must be later than t0"),
        ("body_from_ned_quaternion", dict(w=0, x=0, y=0, z=0), "non-zero"),
        ("camera_position", dict(C_gb=None), "C_gb and offset_gimbal must be given together"),
        ("camera_position", dict(offset_gimbal=None), "C_gb and offset_gimbal must be given together"),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_invalid_values_raise_naming_the_argument(fn, kwargs, match):
    with pytest.raises(ValueError, match=match):
        call(fn, **kwargs)
    still_works()


@pytest.mark.parametrize(
    "fn, kwargs, status",
    [
        ("estimate", dict(pixels=[[300, 200], [300, 200]]), S.coincident_points),
        ("estimate", dict(pixels=[[300, 200], [300 + 1e-12, 200]]), S.coincident_points),
        ("estimate", dict(C_cv=relalt.camera_from_ned(0, 0, 0, 0, 0), pixels=[[300, 100], [340, 400]]), S.ray_above_horizon),
        ("estimate", dict(C_cv=relalt.camera_from_ned(0, 0, 0, 0, 0), pixels=[[320, 240], [340, 400]]), S.ray_above_horizon),
        ("estimate", dict(plane_normal_ned=(0, 0, -1)), S.ray_above_horizon),
        ("estimate", dict(pixels=[[1e5, 1e5], [300, 200]],
                          intrinsics=relalt.Intrinsics(500, 500, 320, 240, (-0.4, 0, 0, 0, 0))), S.undistort_failed),
        ("estimate", dict(pixels=[[1e300, -1e300], [300, 200]]), S.undistort_failed),
        ("estimate", dict(pixels=[[1e12, 240], [300, 200]], intrinsics=relalt.Intrinsics(800, 800, 320, 240),
                          C_cv=relalt.camera_from_ned(0, 0, 0.3, 0, math.pi / 2)), S.ray_above_horizon),
        ("estimate_from_bearings", dict(bearings=[[0, 0, -1], [0.1, 0, 1]]), S.behind_camera),
        ("estimate_from_bearings", dict(bearings=[[1, 0, 0], [0.1, 0, 1]]), S.behind_camera),
        ("estimate_from_bearings", dict(bearings=[[0, 0, 0], [0.1, 0, 1]]), S.behind_camera),
        ("estimate_from_bearings", dict(bearings=[[0.1, 0, 1], [0.3, 0, 3]]), S.coincident_points),
        ("localize_flat", dict(C_cv=relalt.camera_from_ned(0, 0, 0, 0, 0), pixel=[300, 100]), S.ray_above_horizon),
        ("Intrinsics.project", dict(points_camera=[0, 0, -1]), S.behind_camera),
        ("Intrinsics.project", dict(points_camera=[1, 0, 0]), S.behind_camera),
        ("Intrinsics.unproject", dict(pixels=[1e300, 1e300]), S.undistort_failed),
        ("paper_altitude", dict(C_cv=relalt.camera_from_ned(0, 0, 0, 0, math.pi / 2)), S.singular),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_degenerate_geometry_raises_geometry_error(fn, kwargs, status):
    with pytest.raises(relalt.GeometryError) as info:
        call(fn, **kwargs)
    assert info.value.status == status
    assert status.name in str(info.value)
    still_works()


@pytest.mark.parametrize(
    "fn, kwargs",
    [
        ("estimate", dict(length=1.7e308, pixels=[[300, 200], [300.01, 200]])),
        ("estimate", dict(length=1e-317)),
        ("estimate", dict(camera_ned=(1.7976931348623157e308,) * 3, length=1e300)),
        ("localize_flat", dict(altitude=1e300, camera_ned=(0, 0, 1.7976931348623157e308))),
        ("velocity_from_fixes", dict(p0_ned=(-1.7e308, 0, 0), p1_ned=(1.7e308, 0, 0))),
        ("velocity_from_fixes", dict(t0=0.0, t1=5e-324)),
        ("Intrinsics.project", dict(points_camera=[1e300, 0, 1e-10])),
    ],
    ids=["length_overflows_h", "length_subnormal_h", "camera_overflows_points", "localize_overflows",
         "velocity_difference_overflows", "velocity_time_step_subnormal", "project_overflows"],
)
def test_out_of_range_results_raise_instead_of_returning_inf(fn, kwargs):
    with pytest.raises(ValueError, match="out of range.*check the magnitudes of .*(non_finite_input)") as info:
        call(fn, **kwargs)
    assert any(name in str(info.value) for name in kwargs)  # names the argument(s) to check
    still_works()


def test_huge_or_tiny_but_valid_inputs_work():
    ref = relalt.estimate(PX, K, C, 1.5)
    assert relalt.estimate(PX, K, C, 1.5, plane_normal_ned=(0, 0, 1e-200)).altitude == ref.altitude
    assert relalt.estimate(PX, K, C, 1.5, plane_normal_ned=(0, 0, 1e300)).altitude == ref.altitude
    assert relalt.estimate(PX, K, C, 1e300).altitude == pytest.approx(ref.altitude / 1.5 * 1e300, rel=1e-12)
    # A camera at DBL_MAX: the points are still representable, and so is their midpoint.
    far = relalt.estimate(PX, K, C, 1.5, camera_ned=(1.7976931348623157e308,) * 3)
    assert np.isfinite(far.centroid_ned).all()
    b = relalt.Intrinsics(800, 800, 320, 240).unproject([1e300, -1e300])
    assert np.isfinite(b).all() and abs(np.linalg.norm(b) - 1) < 1e-12
    q = relalt.body_from_ned_quaternion(1e200, 1e200, 0, 0)  # a quarter turn of roll, not identity
    np.testing.assert_allclose(q, relalt.body_from_ned(math.pi / 2, 0, 0), atol=1e-15)


# ---- 4. estimate_batch: bad frames give statuses ---------------------------------------------------

@pytest.mark.parametrize(
    "name, index, status",
    [
        ("pixels", (1, 0, 0), S.non_finite_input),
        ("pixels", (1, 1, 1), S.non_finite_input),
        ("C_cv", (1, 0, 0), S.non_finite_input),
        ("C_cv", (1, 2, 2), S.non_finite_input),
        ("length", (1,), S.non_finite_input),
        ("camera_ned", (1, 2), S.non_finite_input),
    ],
)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "neg_inf"])
def test_batch_non_finite_frame_gets_a_status(name, index, status, value):
    arr = np.array(FUNCTIONS["estimate_batch"][1][name], dtype=float)
    arr[index] = value
    b = call("estimate_batch", **{name: arr})
    assert b.status[1] == status
    assert (b.status[[0, 2, 3]] == S.ok).all()
    assert np.isnan(b.altitude[1]) and np.isnan(b.points_ned[1]).all() and np.isnan(b.centroid_ned[1]).all()
    assert np.isfinite(b.points_ned[[0, 2, 3]]).all()


@pytest.mark.parametrize(
    "kwargs, status",
    [
        (dict(C_cv=C * 2), S.bad_rotation),
        (dict(C_cv=np.full((3, 3), np.nan)), S.non_finite_input),
        (dict(length=0.0), S.bad_length),
        (dict(length=np.nan), S.non_finite_input),
        (dict(pixels=np.tile([[300.0, 200.0], [300.0, 200.0]], (N, 1, 1))), S.coincident_points),
    ],
    ids=["shared_rotation_bad", "shared_rotation_nan", "shared_length_zero", "shared_length_nan", "all_coincident"],
)
def test_batch_shared_frame_data_fails_every_frame(kwargs, status):
    b = call("estimate_batch", **kwargs)
    assert (b.status == status).all() and np.isnan(b.altitude).all()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(pixels=np.zeros((N, 2))), r"pixels must have shape \(N, 2, 2\)"),
        (dict(pixels=np.zeros((N, 2, 3))), r"pixels must have shape \(N, 2, 2\)"),
        (dict(pixels=np.zeros((2, 2))), r"pixels must have shape \(N, 2, 2\)"),
        (dict(C_cv=np.zeros((N + 1, 3, 3))), r"C_cv must have shape \(4, 3, 3\) or \(3, 3\)"),
        (dict(C_cv=np.zeros((N, 3))), r"C_cv must have shape"),
        (dict(C_cv=np.zeros(9)), r"C_cv must have shape"),
        (dict(length=np.ones(N - 1)), r"length must have shape \(4,\) or \(\)"),
        (dict(length=np.ones((N, 1))), r"length must have shape"),
        (dict(camera_ned=np.zeros((N, 2))), r"camera_ned must have shape \(4, 3\) or \(3,\)"),
        (dict(camera_ned=5.0), r"camera_ned must have shape"),
        (dict(camera_ned=np.zeros((N + 1, 3))), r"camera_ned must have shape"),
        (dict(plane_normal_ned=np.zeros(2)), r"plane_normal_ned must have shape \(3,\)"),
        (dict(plane_normal_ned=(0, 0, np.nan)), r"plane_normal_ned contains NaN or Inf"),
        (dict(pixels="abc"), r"pixels"),
        (dict(pixels=None), r"pixels"),
        (dict(pixels=np.zeros((N, 2, 2), dtype=complex)), r"pixels"),
        (dict(pixels=np.ma.masked_array(np.zeros((N, 2, 2)))), r"pixels must not be a masked array"),
        (dict(C_cv="abc"), r"C_cv"),
        (dict(C_cv=None), r"C_cv"),
        (dict(length="1"), r"length"),
        (dict(length=None), r"length"),
        (dict(length=np.array(["1"] * N)), r"length"),
        (dict(camera_ned="abc"), r"camera_ned"),
    ],
    ids=lambda v: None,
)
def test_batch_bad_shapes_and_types_raise_naming_the_argument(kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        call("estimate_batch", **kwargs)
    still_works()


def test_batch_empty_and_optional_camera():
    b = relalt.estimate_batch(np.zeros((0, 2, 2)), K, C, 1.0)
    assert len(b) == 0 and b.points_ned.shape == (0, 2, 3)
    b = relalt.estimate_batch(np.zeros((0, 2, 2)), K, np.zeros((0, 3, 3)), np.zeros(0), np.zeros((0, 3)))
    assert len(b) == 0
    one = relalt.estimate_batch(np.tile(PX, (N, 1, 1)), K, C, 1.5, camera_ned=None)
    assert (one.status == S.ok).all()


# ---- 5. memory layouts: never misread ---------------------------------------------------------------

def _layouts(a: np.ndarray):
    """(tag, variant, reference): the variant must give exactly the reference's result."""
    yield "fortran", np.asfortranarray(a), a
    big = np.zeros(tuple(2 * s for s in a.shape) or (1,))
    view = big[tuple(slice(None, None, 2) for _ in a.shape)] if a.ndim else big[0]
    view[...] = a
    yield "strided_view", view, a
    flip = tuple(slice(None, None, -1) for _ in a.shape)
    yield "negative_strides", a[flip].copy()[flip], a
    yield "big_endian", a.astype(">f8"), a
    a32 = a.astype(np.float32)
    yield "float32", a32, a32.astype(np.float64)
    yield "big_endian_float32", a.astype(">f4"), a32.astype(np.float64)
    if np.array_equal(a, np.round(a)) and np.abs(a).max(initial=0) < 2 ** 31:
        yield "int64", a.astype(np.int64), a
        yield "int32", a.astype(np.int32), a
    ro = a.copy()
    ro.setflags(write=False)
    yield "read_only", ro, a
    yield "list", a.tolist(), a
    if a.ndim == 1:
        yield "tuple", tuple(a.tolist()), a
    col = np.zeros(a.shape + (3,))
    col[..., 1] = a
    yield "non_contiguous_slice", col[..., 1], a


def _layout_cases():
    for fn, (_, defaults, arrays, scalars) in FUNCTIONS.items():
        for name in arrays:
            a = np.asarray(defaults[name], dtype=float)
            for tag, _, _ in _layouts(a):
                yield pytest.param(fn, name, tag, id=f"{fn}-{name}-{tag}")
        for name in scalars:
            for tag in ("np_float64", "np_float32", "zero_dim_array", "np_int64"):
                yield pytest.param(fn, name, tag, id=f"{fn}-{name}-{tag}")


@pytest.mark.parametrize("fn, name, tag", list(_layout_cases()))
def test_every_layout_reads_the_same_numbers(fn, name, tag):
    defaults = FUNCTIONS[fn][1]
    if name in FUNCTIONS[fn][2]:
        a = np.asarray(defaults[name], dtype=float)
        variant, ref = next((v, r) for t, v, r in _layouts(a) if t == tag)
    else:
        x = defaults[name]
        variant, ref = {
            "np_float64": (np.float64(x), x),
            "np_float32": (np.float32(x), float(np.float32(x))),
            "zero_dim_array": (np.array(x), x),
            "np_int64": (np.int64(round(x)), float(round(x))),
        }[tag]
    assert_same(call(fn, **{name: variant}), call(fn, **{name: ref}))


@pytest.mark.parametrize(
    "name, variant",
    [
        ("pixels", np.broadcast_to(PX, (N, 2, 2))),
        ("C_cv", np.broadcast_to(C, (N, 3, 3))),
        ("length", np.broadcast_to(1.5, (N,))),
        ("camera_ned", np.broadcast_to([10.0, -5.0, -60.0], (N, 3))),
        ("pixels", np.tile(PX, (N, 1, 1)).transpose(0, 2, 1).copy().transpose(0, 2, 1)),
        ("C_cv", np.asfortranarray(np.tile(C, (N, 1, 1)))),
        ("pixels", np.tile(PX, (N, 1, 1)).astype(">f8")),
        ("pixels", np.tile(PX, (2 * N, 1, 1))[::2]),
        ("pixels", np.tile(PX, (N, 1, 1))[::-1]),
    ],
    ids=["pixels_zero_stride", "C_cv_zero_stride", "length_zero_stride", "camera_zero_stride",
         "pixels_transposed_view", "C_cv_fortran", "pixels_big_endian", "pixels_every_other", "pixels_reversed"],
)
def test_batch_layouts_read_the_same_numbers(name, variant):
    assert_same(call("estimate_batch", **{name: variant}), call("estimate_batch"))


# ---- estimate()'s own argument parsing (it binds its arguments itself, for speed) --------------

@pytest.mark.parametrize("args, kwargs, match", [
    ((PX,), {}, "missing required argument 'intrinsics'"),
    ((PX, K, C), {}, "missing required argument 'length'"),
    ((PX, K, C, 1.5), dict(foo=1), "unexpected keyword argument 'foo'"),
    ((PX, K, C, 1.5), dict(pixels=PX), "multiple values for argument 'pixels'"),
    ((PX, K, C, 1.5, (0, 0, 0)), dict(camera_ned=(0, 0, 0)), "multiple values for argument 'camera_ned'"),
    ((PX, K, C, 1.5, (0, 0, 0), (0, 0, 1), 0.5), {}, "at most 6 positional arguments"),
    ((), dict(intrinsics=K, C_cv=C, length=1.5), "missing required argument 'pixels'"),
])
def test_estimate_argument_binding_errors(args, kwargs, match):
    with pytest.raises(TypeError, match=match):
        relalt.estimate(*args, **kwargs)
    still_works()


def test_estimate_positional_and_keyword_calls_agree():
    p_c, n = np.array([10.0, -5.0, -60.0]), np.array([0.0, 0.05, 1.0])
    ref = relalt.estimate(PX, K, C, 1.5, p_c, n, pixel_sigma=0.5)
    for r in (relalt.estimate(PX, K, C, 1.5, p_c, plane_normal_ned=n, pixel_sigma=0.5),
              relalt.estimate(pixel_sigma=0.5, plane_normal_ned=n, camera_ned=p_c, length=1.5, C_cv=C,
                              intrinsics=K, pixels=PX),
              relalt.estimate(PX, K, C_cv=C, length=1.5, camera_ned=p_c, plane_normal_ned=n, pixel_sigma=0.5)):
        assert_same(r, ref)
        np.testing.assert_array_equal(r.centroid_cov, ref.centroid_cov)
    # The defaults are (0, 0, 0) and (0, 0, 1), given or not.
    assert_same(relalt.estimate(PX, K, C, 1.5), relalt.estimate(PX, K, C, 1.5, (0, 0, 0), (0, 0, 1)))
    assert np.isnan(relalt.estimate(PX, K, C, 1.5).altitude_sigma)


def test_messages_print_the_number_given():
    # "%g", not std::to_string's fixed six decimals ("-2.000000", "0.000000" for 1e-317).
    with pytest.raises(ValueError, match=r"length must be > 0, got -2$"):
        relalt.estimate(PX, K, C, -2.0)
    with pytest.raises(ValueError, match=r"fx must be > 0, got -1e-317$"):
        relalt.Intrinsics(-1e-317, 800, 320, 240)


# ---- overlay: draw_frame, zoom_crop, contact_sheet, OverlayWriter, write_image -----------------

IMG = np.full((48, 64), 90, np.uint8)
PTS = np.array([[10.0, 12.0], [40.0, 30.0]])
OVERLAY: Dict[str, Tuple[Callable[..., Any], Dict[str, Any]]] = {
    "draw_frame": (relalt.draw_frame, dict(image=IMG, points=PTS, states=(0, 1), altitude=3.0, altitude_sigma=0.1,
                                           status="ok", frame=0, time=0.0, clicks=PTS + 2)),
    "zoom_crop": (relalt.zoom_crop, dict(image=IMG, centre=(10.0, 12.0), radius=4, zoom=3)),
    "contact_sheet": (relalt._core.contact_sheet, dict(images=[IMG, IMG], frames=[0, 5], points=np.stack([PTS, PTS]),
                                                       states=[[0, 0], [2, 1]], altitude=[3.0, np.nan],
                                                       altitude_sigma=[0.1, np.nan], status=["ok", "point_lost"],
                                                       clicks=PTS, times=[0.0, 0.2], notes=["a note"], columns=2,
                                                       crop_radius=5, zoom=2, max_header_width=640)),
    "write_image": (relalt.write_image, dict(path="/nonexistent-dir/x.png", image=IMG)),
}


def overlay_call(fn: str, **over: Any) -> Any:
    f, kw = OVERLAY[fn]
    return f(**{**kw, **over})


def test_overlay_calls_work_with_their_defaults(tmp_path):
    assert overlay_call("draw_frame").shape == (48, 64, 3)
    assert overlay_call("zoom_crop").shape == (27, 27, 3)
    sheet, layout = overlay_call("contact_sheet")
    assert sheet.dtype == np.uint8 and sheet.ndim == 3 and len(layout["crops"]) == 2
    overlay_call("write_image", path=str(tmp_path / "x.png"))
    assert (tmp_path / "x.png").stat().st_size > 0


@pytest.mark.parametrize("fn, name, bad, exc, match", [
    ("draw_frame", "image", IMG.astype(np.float32), TypeError, "image must have dtype uint8"),
    ("draw_frame", "image", np.zeros((4, 4, 4), np.uint8), ValueError, "image must have shape"),
    ("draw_frame", "image", None, TypeError, "image must be a numpy uint8 array"),
    ("draw_frame", "points", np.zeros(4), ValueError, r"points must have shape \(P, 2\), P in \[2, 32\]"),
    ("draw_frame", "points", np.zeros((33, 2)), ValueError, r"points must have shape \(P, 2\), P in \[2, 32\]"),
    ("draw_frame", "points", "ab", TypeError, "points"),
    ("draw_frame", "points", PTS * np.inf, ValueError, "points must be finite or NaN"),
    ("draw_frame", "states", (0, 3), ValueError, "states must hold PointState values"),
    ("draw_frame", "states", (0, 0.5), ValueError, "states must hold PointState values"),
    ("draw_frame", "states", (0, 1, 2), ValueError, r"states must have shape \(2,\)"),
    ("draw_frame", "altitude", "3", TypeError, "altitude"),
    ("draw_frame", "altitude", [3.0], TypeError, "altitude must be a number"),
    ("draw_frame", "altitude", np.inf, ValueError, "altitude must be finite or NaN"),
    ("draw_frame", "altitude_sigma", None, TypeError, "altitude_sigma"),
    ("draw_frame", "status", 5, TypeError, "status must be a str"),
    ("draw_frame", "frame", 1.5, TypeError, "frame must be an integer"),
    ("draw_frame", "frame", -2, ValueError, r"frame must be in \[-1,"),
    ("draw_frame", "frame", True, TypeError, "frame must be an integer"),
    ("draw_frame", "time", "t", TypeError, "time"),
    ("draw_frame", "clicks", np.zeros(3), ValueError, r"clicks must have shape \(2, 2\)"),
    ("draw_frame", "clicks", PTS * np.nan, ValueError, "clicks"),
    ("draw_frame", "has_estimate", 1, TypeError, "has_estimate must be True, False or None"),
    ("zoom_crop", "image", IMG[:, ::2], ValueError, "ascontiguousarray"),
    ("zoom_crop", "centre", (1.0, 2.0, 3.0), ValueError, r"centre must have shape \(2,\)"),
    ("zoom_crop", "centre", (np.inf, 2.0), ValueError, "centre must be finite or NaN"),
    ("zoom_crop", "radius", 0, ValueError, r"radius must be in \[1, 512\], got 0"),
    ("zoom_crop", "radius", 10 ** 30, ValueError, "radius must be in"),
    ("zoom_crop", "zoom", 2.0, TypeError, "zoom must be an integer, got float"),
    ("zoom_crop", "zoom", 33, ValueError, r"zoom must be in \[1, 32\]"),
    ("contact_sheet", "images", IMG, TypeError, "images must be a list or tuple"),
    ("contact_sheet", "images", [], ValueError, "images must not be empty"),
    ("contact_sheet", "images", [IMG, IMG.astype(float)], TypeError, r"images\[1\] must have dtype uint8"),
    ("contact_sheet", "images", [IMG, np.zeros((0, 5), np.uint8)], ValueError, r"images\[1\] is empty"),
    ("contact_sheet", "frames", [0], ValueError, r"frames must have shape \(2,\)"),
    ("contact_sheet", "frames", [0, 1.5], ValueError, "frames must hold frame numbers"),
    ("contact_sheet", "points", np.stack([PTS]), ValueError, r"points must have shape \(N, P, 2\), N = len\(images\)"),
    ("contact_sheet", "states", [[0, 0], [0, 7]], ValueError, "states must hold PointState values"),
    ("contact_sheet", "altitude", [3.0], ValueError, r"altitude must have shape \(2,\)"),
    ("contact_sheet", "altitude_sigma", [0.1, np.inf], ValueError, "altitude_sigma must be finite or NaN"),
    ("contact_sheet", "status", ["ok"], ValueError, "status must have one string per image"),
    ("contact_sheet", "status", "ok", TypeError, "status must be a list or tuple of str"),
    ("contact_sheet", "status", ["ok", 3], TypeError, "status must hold only str"),
    ("contact_sheet", "clicks", [1, 2], ValueError, r"clicks must have shape \(2, 2\)"),
    ("contact_sheet", "times", [0.0], ValueError, r"times must have shape \(2,\)"),
    ("contact_sheet", "notes", "note", TypeError, "notes must be a list or tuple of str"),
    ("contact_sheet", "columns", 0, ValueError, r"columns must be in \[1, 64\]"),
    ("contact_sheet", "crop_radius", 201, ValueError, r"crop_radius must be in \[1, 200\]"),
    ("contact_sheet", "zoom", None, TypeError, "zoom must be an integer"),
    ("contact_sheet", "max_header_width", 10, ValueError, r"max_header_width must be in \[64, 16384\]"),
    ("write_image", "path", 5, TypeError, "path must be a str"),
    ("write_image", "path", "/nonexistent-dir/x.png", ValueError, "cannot write /nonexistent-dir/x.png"),
    ("write_image", "path", "x.unknown-extension", ValueError, "cannot write x.unknown-extension"),
    ("write_image", "image", [[1, 2]], TypeError, "image must be a numpy uint8 array"),
])
def test_overlay_bad_arguments_raise_naming_the_argument(fn, name, bad, exc, match):
    with pytest.raises(exc, match=match):
        overlay_call(fn, **{name: bad})
    assert overlay_call("draw_frame").shape == (48, 64, 3)  # still works


@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(fps=0.0), ValueError, "fps must be > 0, got 0"),
    (dict(fps=np.nan), ValueError, "fps"),
    (dict(fps="25"), TypeError, "fps"),
    (dict(size=(64,)), ValueError, r"size must have shape \(2,\)"),
    (dict(size=(64.5, 48)), ValueError, r"size must be \(width, height\)"),
    (dict(size=(0, 48)), ValueError, r"size must be \(width, height\)"),
    (dict(codecs=("mp4",)), ValueError, "codecs: 'mp4' is not a FourCC"),
    (dict(codecs="mp4v"), TypeError, "codecs must be a list or tuple of str"),
    (dict(stem=3), TypeError, "stem must be a str"),
    (dict(stem=""), ValueError, "stem must not be empty"),
    (dict(codecs=(), png_fallback=False), ValueError, "cannot write the overlay at .*: no codec opened"),
])
def test_overlay_writer_bad_arguments(tmp_path, kwargs, exc, match):
    kw = dict(stem=str(tmp_path / "ov"), fps=25.0, size=(64, 48))
    kw.update(kwargs)
    with pytest.raises(exc, match=match):
        relalt.OverlayWriter(**kw)


def test_overlay_writer_write_errors(tmp_path):
    w = relalt.OverlayWriter(str(tmp_path / "ov"), 25.0, (64, 48))
    w.write(IMG)
    with pytest.raises(ValueError, match="image: the overlay's frames are 32x48, not the size given"):
        w.write(np.zeros((48, 32), np.uint8))
    with pytest.raises(TypeError, match="image must have dtype uint8"):
        w.write(IMG.astype(np.int16))
    w.close()
    with pytest.raises(RuntimeError, match="closed"):
        w.write(IMG)
    assert w.frames == 1
