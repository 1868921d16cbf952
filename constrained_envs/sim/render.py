"""Camera on the motion plane and visual-only markers (``ER_TINY_RENDERER``, works headless), and
whether PyBullet's GUI can open here (:func:`gui_unavailable_reason`)."""

from __future__ import annotations

import math
import os
import socket
import sys

import numpy as np
import pybullet

from constrained_envs.sim.scene import MARKER_Y, create_marker, marker_colour

_HIDDEN = (0.0, 100.0, 0.0)
_IDENTITY = (0.0, 0.0, 0.0, 1.0)


class PlaneCamera:
    """Looks at the motion plane along world +y (x to the right, z up), centred on joint 1.

    The view shows ``1.15 * reach`` (m) around joint 1 along the shorter image side.
    """

    def __init__(self, cid: int, reach: float) -> None:
        self._cid = cid
        self._reach = float(reach)
        self._markers: dict[str, int] = {}
        self._matrices: tuple | None = None

    def _place_markers(self, markers: dict[str, np.ndarray]) -> None:
        kw = {"physicsClientId": self._cid}
        for name, point in markers.items():
            if name not in self._markers:
                self._markers[name] = create_marker(self._cid, marker_colour(len(self._markers)))
            pos = (float(point[0]), MARKER_Y, float(point[1]))
            pybullet.resetBasePositionAndOrientation(self._markers[name], pos, _IDENTITY, **kw)
        for name, body in self._markers.items():
            if name not in markers:
                pybullet.resetBasePositionAndOrientation(body, _HIDDEN, _IDENTITY, **kw)

    def _view(self, width: int, height: int) -> tuple:
        if self._matrices is None or self._matrices[0] != (width, height):
            kw = {"physicsClientId": self._cid}
            distance = 6.0 * self._reach
            half = 1.15 * self._reach
            aspect = width / height
            fov = math.degrees(2.0 * math.atan(half / distance / min(1.0, aspect)))
            view = pybullet.computeViewMatrix(
                cameraEyePosition=(0.0, -distance, 0.0), cameraTargetPosition=(0.0, 0.0, 0.0),
                cameraUpVector=(0.0, 0.0, 1.0), **kw,
            )
            proj = pybullet.computeProjectionMatrixFOV(
                fov, aspect, 0.5 * distance, 1.5 * distance, **kw
            )
            self._matrices = ((width, height), view, proj)
        return self._matrices[1], self._matrices[2]

    def render(
        self, width: int, height: int, markers: dict[str, np.ndarray] | None = None
    ) -> np.ndarray:
        """RGB image (``height``, ``width``, 3) uint8; ``markers`` maps names to plane points
        ``(x, z)`` shown as small spheres (created once, then moved; unnamed ones hidden)."""
        width, height = int(width), int(height)
        if width <= 0 or height <= 0:
            raise ValueError(f"width and height must be > 0, got {width}x{height}")
        self._place_markers(markers or {})
        view, proj = self._view(width, height)
        _, _, rgba, _, _ = pybullet.getCameraImage(
            width, height, view, proj, renderer=pybullet.ER_TINY_RENDERER,
            physicsClientId=self._cid,
        )
        return np.ascontiguousarray(
            np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
        )


def gui_unavailable_reason() -> str | None:
    """Why PyBullet's GUI cannot open on this machine, or ``None`` when it can.

    On macOS and Windows the GUI is assumed to open. Elsewhere (X11) the X
    server that ``DISPLAY`` names must accept a connection: without one
    ``pybullet.connect(pybullet.GUI)`` ends the whole Python process (or hangs),
    so callers check first.
    """
    if sys.platform in ("darwin", "win32"):
        return None
    display = os.environ.get("DISPLAY", "")
    if not display:
        return "DISPLAY is not set (no X server)"
    host, _, screen = display.rpartition(":")
    try:
        number = int(screen.split(".")[0])
    except ValueError:
        return f"DISPLAY={display!r} is not an X display name"
    try:
        if host in ("", "unix"):
            with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
                sock.settimeout(1.0)
                sock.connect(f"/tmp/.X11-unix/X{number}")
        else:
            with socket.create_connection((host, 6000 + number), timeout=1.0):
                pass
    except OSError as exc:
        return f"cannot connect to the X server of DISPLAY={display!r} ({exc})"
    return None
