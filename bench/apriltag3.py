"""The AprilTag 3 C library (Debian's libapriltag3) through ctypes, for the marker benchmarks.

Only what a measurement needs: a tag36h11 detector with its decimation, blur, edge refinement and
thread count, run on a grey numpy image, giving each detection's id and corners in relalt's
convention (pixel centres at integer coordinates; the marker's own top-left, top-right,
bottom-right, bottom-left, as OpenCV's aruco gives them). `load()` is None when the library is
not installed.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from typing import Dict, Optional

import numpy as np


class _ImageU8(ctypes.Structure):
    _fields_ = [("width", ctypes.c_int32), ("height", ctypes.c_int32), ("stride", ctypes.c_int32),
                ("buf", ctypes.POINTER(ctypes.c_uint8))]


class _Detector(ctypes.Structure):
    # The leading fields of struct apriltag_detector (apriltag.h, 3.x): the ones set here.
    _fields_ = [("nthreads", ctypes.c_int), ("quad_decimate", ctypes.c_float), ("quad_sigma", ctypes.c_float),
                ("refine_edges", ctypes.c_bool), ("decode_sharpening", ctypes.c_double), ("debug", ctypes.c_bool)]


class _Detection(ctypes.Structure):
    _fields_ = [("family", ctypes.c_void_p), ("id", ctypes.c_int), ("hamming", ctypes.c_int),
                ("decision_margin", ctypes.c_float), ("H", ctypes.c_void_p), ("c", ctypes.c_double * 2),
                ("p", (ctypes.c_double * 2) * 4)]


class _ZArray(ctypes.Structure):
    _fields_ = [("el_sz", ctypes.c_size_t), ("size", ctypes.c_int), ("alloc", ctypes.c_int), ("data", ctypes.c_void_p)]


# AprilTag's corners wrap the other way round from OpenCV's, from the top-right; its pixel centres
# are at +0.5 (checked against ViSP's published corners and exact renders: the 12 photo tags are
# (+0.50, +0.50) px off with this order, and no other order of the four is within 0.7 px).
_ORDER = (1, 0, 3, 2)
_OFFSET = 0.5


class AprilTag3:
    """A tag36h11 detector. decimate: quad_decimate (the library's default 2); sigma: quad_sigma."""

    def __init__(self, lib: ctypes.CDLL, decimate: float = 2.0, sigma: float = 0.0, refine_edges: bool = True,
                 threads: int = 1) -> None:
        self._lib = lib
        self._det = lib.apriltag_detector_create()
        self._fam = lib.tag36h11_create()
        lib.apriltag_detector_add_family_bits(self._det, self._fam, 2)
        d = ctypes.cast(self._det, ctypes.POINTER(_Detector)).contents
        d.nthreads, d.quad_decimate, d.quad_sigma, d.refine_edges = threads, decimate, sigma, refine_edges

    def detect(self, grey: np.ndarray) -> Dict[int, np.ndarray]:
        """Every tag found: id → (4, 2) corners."""
        img = np.ascontiguousarray(grey, dtype=np.uint8)
        im = _ImageU8(img.shape[1], img.shape[0], img.strides[0], img.ctypes.data_as(ctypes.POINTER(ctypes.c_uint8)))
        za = self._lib.apriltag_detector_detect(self._det, ctypes.byref(im))
        out: Dict[int, np.ndarray] = {}
        try:
            z = ctypes.cast(za, ctypes.POINTER(_ZArray)).contents
            ptrs = ctypes.cast(z.data, ctypes.POINTER(ctypes.c_void_p))
            for k in range(z.size):
                det = ctypes.cast(ptrs[k], ctypes.POINTER(_Detection)).contents
                p = np.array([[det.p[i][0], det.p[i][1]] for i in range(4)])
                out[det.id] = p[list(_ORDER)] - _OFFSET
        finally:
            self._lib.apriltag_detections_destroy(za)
        return out

    def __del__(self) -> None:
        try:
            self._lib.apriltag_detector_destroy(self._det)
            self._lib.tag36h11_destroy(self._fam)
        except Exception:
            pass


def load() -> Optional[ctypes.CDLL]:
    """libapriltag.so.3, its functions typed; None when it is not installed."""
    name = ctypes.util.find_library("apriltag") or "libapriltag.so.3"
    try:
        lib = ctypes.CDLL(name)
    except OSError:
        return None
    vp = ctypes.c_void_p
    for fn, res, args in (("apriltag_detector_create", vp, []), ("tag36h11_create", vp, []),
                          ("apriltag_detector_add_family_bits", None, [vp, vp, ctypes.c_int]),
                          ("apriltag_detector_detect", vp, [vp, ctypes.POINTER(_ImageU8)]),
                          ("apriltag_detections_destroy", None, [vp]), ("apriltag_detector_destroy", None, [vp]),
                          ("tag36h11_destroy", None, [vp])):
        f = getattr(lib, fn)
        f.restype, f.argtypes = res, args
    return lib
