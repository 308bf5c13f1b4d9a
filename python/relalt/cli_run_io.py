"""What ``relalt run`` reads and writes around the pipeline, so that a run never misleads:

- the video, opened and read with OpenCV's (and GStreamer's/FFmpeg's) own messages kept off the
  terminal, relalt's one line saying what is wrong instead (an empty file, not a video, no
  decoder), and a video that ends before the frame count its header announces said;
- the calibration's image size checked against the video's (or scaled with --scale-intrinsics),
  and a calibration without distortion coefficients said;
- the output folder: written as a temporary sibling and renamed into place at the end, so that
  it holds only this run's files, and nothing when the run fails; a previous run there is
  replaced (and said), a folder holding anything else refused.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import io
import os
import re
import shutil
import sys
import tempfile
import uuid
import weakref
from typing import Any, Iterator, List, Optional, Tuple

#: What a relalt run writes into its folder (and only that is replaced by a new run).
RUN_FILES = {"frames.csv", "top_view.png", "altitude.png", "velocity.png", "ground.png", "contact.png",
             "target.geojson", "overlay.mp4", "overlay.avi", "overlay", ".done.json"}
TMP_PREFIX = ".tmp-"


class RunError(Exception):
    """A user error of relalt run (one line)."""


@contextlib.contextmanager
def quiet_stderr() -> Iterator[List[str]]:
    """Keeps what C libraries print on stderr meanwhile (OpenCV, GStreamer, FFmpeg) off the
    terminal; the list gets its lines after the block (relalt's message may quote them)."""
    said: List[str] = []
    sys.stderr.flush()
    libc = ctypes.CDLL(None)
    with tempfile.TemporaryFile() as tmp:
        saved = os.dup(2)
        try:
            os.dup2(tmp.fileno(), 2)
            yield said
        finally:
            libc.fflush(None)
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            said.extend(x for x in tmp.read().decode("utf-8", "replace").splitlines() if x.strip())


class _Fd2Session:
    """fd 2 sent to a temporary file for as long as a Video is open: its frames are decoded ahead
    on a thread of relalt._core, so what FFmpeg/GStreamer print comes at any time, not only
    inside a read(). Python's own sys.stderr is given a stream on the original fd meanwhile, so
    relalt's messages (and tracebacks, progress bars) still reach the terminal."""

    def __init__(self) -> None:
        self.users = 0
        self.tmp: Any = None
        self.saved = -1
        self.ours: Any = None  # the sys.stderr given to Python meanwhile
        self.theirs: Any = None  # the sys.stderr it replaced

    def hold(self) -> int:
        """Starts (or joins) the session; returns where the caller's messages start in the file."""
        if self.users == 0:
            _flush_stderr()
            self.tmp = tempfile.TemporaryFile()
            self.saved = os.dup(2)
            os.dup2(self.tmp.fileno(), 2)
            self.ours = self.theirs = None
            try:
                real = sys.stderr is not None and sys.stderr.fileno() == 2
            except (AttributeError, OSError, ValueError):  # pytest's capsys, io.StringIO, a closed stream
                real = False
            if real:
                self.theirs = sys.stderr
                raw = io.FileIO(os.dup(self.saved), "w")
                self.ours = io.TextIOWrapper(raw, encoding=sys.stderr.encoding, errors=sys.stderr.errors,
                                             line_buffering=True, write_through=True)
                sys.stderr = self.ours
        self.users += 1
        return self.tmp.seek(0, os.SEEK_END)

    def said(self, since: int) -> List[str]:
        """The lines written on fd 2 since `since`."""
        _flush_stderr()
        size = os.fstat(self.tmp.fileno()).st_size
        text = os.pread(self.tmp.fileno(), max(0, size - since), since) if size > since else b""
        return [x for x in text.decode("utf-8", "replace").splitlines() if x.strip()]

    def release(self) -> None:
        self.users -= 1
        if self.users > 0:
            return
        _flush_stderr()
        if self.ours is not None:
            self.ours.flush()
            if sys.stderr is self.ours:  # else someone replaced it meanwhile: theirs to restore
                sys.stderr = self.theirs
                self.ours.close()
        os.dup2(self.saved, 2)
        os.close(self.saved)
        self.tmp.close()
        self.tmp = self.ours = self.theirs = None
        self.saved = -1


def _flush_stderr() -> None:
    with contextlib.suppress(Exception):
        sys.stderr.flush()
    ctypes.CDLL(None).fflush(None)


_FD2 = _Fd2Session()
_OPEN: "weakref.WeakSet[Video]" = weakref.WeakSet()


@atexit.register
def _close_all() -> None:
    for v in list(_OPEN):
        v.close()


class Video:
    """A FrameSource read quietly; counts the frames read against the header's count. fd 2 is kept
    off the terminal from the opening until close() (at the end of the frames, at ended_early(), or
    when the Video goes away); the decoder's lines meanwhile are in decoder_said."""

    def __init__(self, core: Any, path: str):
        if os.path.isfile(path) and os.path.getsize(path) == 0:
            raise RunError(f"--video {path}: an empty file")
        os.environ.setdefault("OPENCV_LOG_LEVEL", "OFF")
        self._since: Optional[int] = None
        try:
            with quiet_stderr() as said:
                self.src = core.FrameSource(path)
        except ValueError as e:
            raise RunError(f"--video {path}: {self._why(str(e), said, path)}") from None
        self.path = path
        self.announced = self.src.count
        self.fps = self.src.fps
        self.read_count = 0
        self.stop_at: Optional[int] = None  # relalt run --end: frames after this are not read
        self.decoder_said: List[str] = []
        self._since = _FD2.hold()
        _OPEN.add(self)

    def close(self) -> None:
        """Stops the decoding thread, keeps what the decoder said, gives fd 2 back. Idempotent."""
        if self._since is None:
            return
        self.src.close()  # joined first: nothing more can come from it
        self.decoder_said.extend(_FD2.said(self._since))
        self._since = None
        _FD2.release()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()

    @staticmethod
    def _why(msg: str, said: List[str], path: str) -> str:
        text = " ".join(said).lower()
        if "codec" in text or "decoder" in text:
            return "no decoder for its codec in this OpenCV build (convert it, e.g. to MJPEG .avi or a folder of PNGs)"
        with open(path, "rb") as f:
            head = f.read(16)
        if not head or all(32 <= b < 127 or b in (9, 10, 13) for b in head):
            return "not a video (a text file?)"
        first = msg.splitlines()[0]
        return first[first.index(path) + len(path):].lstrip(": ") or "not a video OpenCV can open" if path in first else first

    def read(self) -> Any:
        img = self.src.read()
        if img is not None:
            self.read_count += 1
        else:
            self.close()
        return img

    def ended_early(self) -> Optional[str]:
        """One line when the video ended before the frame count its header announced (the reading
        is over: the Video is closed)."""
        self.close()
        expected = self.announced if self.stop_at is None else min(self.announced, self.stop_at)
        if self.src.is_folder or self.announced <= 0 or self.read_count >= expected:
            return None
        return (f"the video ended after {self.read_count} of the {self.announced} frames its header announces "
                f"(a truncated or damaged file?{' the decoder reported errors' if self.decoder_said else ''})")


# ---- calibration ----------------------------------------------------------------------------------

def calibration_size(path: str) -> Tuple[Optional[Tuple[int, int]], bool]:
    """(image_width, image_height) of an OpenCV calibration YAML/XML (None when it does not say),
    and whether it has distortion_coefficients."""
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
    except OSError:
        return None, True
    def num(key: str) -> Optional[int]:
        m = re.search(rf"(?:^|\n)\s*{key}\s*:\s*(\d+)", text) or re.search(rf"<{key}>\s*(\d+)\s*</{key}>", text)
        return int(m.group(1)) if m else None
    w, h = num("image_width"), num("image_height")
    return ((w, h) if w and h else None), "distortion_coefficients" in text


def check_calibration(core: Any, K: Any, path: str, size: Tuple[int, int], scale: bool) -> Tuple[Any, List[str]]:
    """The intrinsics to use for frames of `size` (w, h), and the warning lines. RunError when the
    calibration's size differs and --scale-intrinsics is not given."""
    cal, has_dist = calibration_size(path)
    notes = []
    if not has_dist:
        notes.append(f"--intrinsics {path} has no distortion_coefficients: no lens distortion assumed")
    if cal is None:
        notes.append(f"--intrinsics {path} does not say its image size (image_width/height): "
                     f"cannot check it against the video's {size[0]}x{size[1]}")
        return K, notes
    if cal == size:
        return K, notes
    if not scale:
        raise RunError(f"--intrinsics {path} is a calibration of {cal[0]}x{cal[1]} images, the video's are "
                       f"{size[0]}x{size[1]}: recalibrate, or pass --scale-intrinsics to scale it (same lens and "
                       "field of view, resized)")
    sx, sy = size[0] / cal[0], size[1] / cal[1]
    if abs(sx - sy) > 0.01 * max(sx, sy):
        raise RunError(f"--intrinsics {path} ({cal[0]}x{cal[1]}) and the video ({size[0]}x{size[1]}) differ in aspect "
                       "ratio: the video is cropped, not resized; --scale-intrinsics cannot fix that: recalibrate")
    K2 = core.Intrinsics(K.fx * sx, K.fy * sy, (K.cx + 0.5) * sx - 0.5, (K.cy + 0.5) * sy - 0.5, list(K.distortion))
    notes.append(f"--scale-intrinsics: the {cal[0]}x{cal[1]} calibration scaled by {sx:.4g} x {sy:.4g} to the video's "
                 f"{size[0]}x{size[1]}")
    return K2, notes


# ---- the output folder ----------------------------------------------------------------------------

def prepare_out(out: str) -> Tuple[str, bool]:
    """A new temporary folder beside `out` to write the run into, and whether `out` holds a
    previous run (that publish() replaces). RunError for an --out that is a file or a folder of
    other things."""
    final = os.path.abspath(out)
    if os.path.exists(final) and not os.path.isdir(final):
        raise RunError(f"--out {out}: is a file, not a folder")
    previous = False
    if os.path.isdir(final):
        others = sorted(x for x in os.listdir(final) if x not in RUN_FILES and not x.startswith("overlay"))
        if others:
            raise RunError(f"--out {out}: the folder holds files that are not a relalt run's "
                           f"({', '.join(others[:3])}{', ...' if len(others) > 3 else ''}): give another --out")
        previous = bool(os.listdir(final))
    parent = os.path.dirname(final)
    if not os.path.isdir(parent):
        raise RunError(f"--out {out}: no such folder {parent}")
    if not os.path.exists(final) and os.path.basename(final).startswith(TMP_PREFIX):
        # Already a temporary folder of a caller that publishes it itself (relalt batch).
        os.mkdir(final)
        return final, False
    tmp = os.path.join(parent, f"{TMP_PREFIX}{os.path.basename(final)}-{uuid.uuid4().hex[:8]}")
    try:
        os.mkdir(tmp)
    except OSError as e:
        raise RunError(f"--out {out}: cannot write in {parent} ({e.strerror})") from None
    return tmp, previous


def publish(tmp: str, out: str) -> None:
    """tmp becomes out; an older out is moved aside first (a rename cannot replace a folder) and
    removed after."""
    final = os.path.abspath(out)
    if os.path.abspath(tmp) == final:
        return
    old = None
    if os.path.exists(final):
        old = os.path.join(os.path.dirname(final), f"{TMP_PREFIX}old-{os.path.basename(final)}-{uuid.uuid4().hex[:8]}")
        os.rename(final, old)
    os.rename(tmp, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def discard(tmp: str) -> None:
    shutil.rmtree(tmp, ignore_errors=True)
