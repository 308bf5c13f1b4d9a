"""Exceptions raised by relalt."""

from __future__ import annotations


class GeometryError(ValueError):
    """The inputs are valid but the geometry is degenerate (a ray at or above the horizon,
    coincident points, a point behind the camera, ...). ``status`` holds the ``relalt.Status``."""

    def __init__(self, status: object, message: str) -> None:
        super().__init__(message)
        self.status = status


class TrackerError(ValueError):
    """Tracker.init() could not start (no trackable corner near a point, both points on the same
    corner, ...) or update() failed. ``status`` holds the ``relalt.TrackStatus``, ``result`` the
    ``relalt.TrackResult`` with each point's state and cause."""

    def __init__(self, status: object, message: str, result: object = None) -> None:
        super().__init__(message)
        self.status = status
        self.result = result
