"""A picture of the motion plane: the arm, the surface, the desired path, the contact and the forces.

:func:`draw_scene` draws a :class:`Scene` (plain numbers in the motion plane
``(x, z)``, metres and newtons, joint 1 at the origin, z up) into an RGB image
of any size with Pillow: the physical surface (a wall or mirror face, or the
circle's disc), the growth surface of a fine-motion task (dashed), the desired
tool-centre path over the episode (a thin line) with the current desired
point, the two links and the tool at their true size, the contact point, and
two arrows from it drawn side by side at the same scale: the force the sensor
reads on the tool and the desired one (``f_d`` along the surface normal,
towards the robot). A caption states time, forces and errors.

The view is centred on joint 1 and shows ``1.15 · reach`` (m) around it
along the shorter image side (as :class:`~constrained_envs.sim.render.PlaneCamera`).
Drawn at twice the size and downsampled (anti-aliased lines).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from constrained_envs.model.constraints import CircleConstraint, Constraint, PlaneConstraint

#: Half the view (m) along the shorter image side, as a multiple of the arm's reach.
VIEW_HALF_REACH = 1.15
#: Length (m, in the plane) of the arrow of the scene's reference force.
ARROW_REACH_FRACTION = 0.3
_SUPERSAMPLE = 2

_BACKGROUND = (250, 250, 247)
_SURFACE = (150, 150, 160)
_GROWTH = (120, 120, 200)
_PATH = (255, 165, 60)
_LINK = (40, 70, 130)
_JOINT = (20, 20, 20)
_TOOL = (200, 40, 40)
_CONTACT = (20, 150, 60)
_SENSED = (200, 40, 40)
_DESIRED = (20, 150, 60)
_TEXT = (20, 20, 20)


@dataclass(frozen=True)
class Scene:
    """One frame's content, in the motion plane (m, N, rad; see the module docstring).

    ``q`` the true joint angles; ``surface`` the physical surface as the tool
    centre sees it (``φ = 0`` where the tool centre touches it; its face lies
    ``tool_radius`` beyond) or ``None``; ``guide`` a surface drawn dashed (the
    growth surface a fine-motion controller keeps the tool centre on,
    :func:`grown_surface`) or ``None``;
    ``path`` the desired tool-centre path (N×2); ``target`` the desired
    tool-centre point now; ``force`` the sensed force on the tool; ``desired_force``
    the desired force on the tool (``None`` when no force is desired);
    ``contact`` whether the tool touches the surface; ``force_scale`` the force
    (N) whose arrow is ``ARROW_REACH_FRACTION · reach`` long; ``caption`` lines of text.
    """

    l1: float
    l2: float
    q: tuple[float, float]
    tool_radius: float
    surface: Constraint | None
    guide: Constraint | None
    path: np.ndarray
    target: tuple[float, float]
    force: tuple[float, float]
    desired_force: tuple[float, float] | None
    contact: bool
    force_scale: float
    caption: tuple[str, ...] = ()

    @property
    def reach(self) -> float:
        return self.l1 + self.l2

    def joints(self) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """Joint 1, joint 2 and the tool centre (m)."""
        q1, q2 = self.q
        elbow = (self.l1 * math.cos(q1), self.l1 * math.sin(q1))
        tool = (elbow[0] + self.l2 * math.cos(q1 + q2), elbow[1] + self.l2 * math.sin(q1 + q2))
        return (0.0, 0.0), elbow, tool

    def contact_point(self) -> tuple[float, float]:
        """Where the tool touches the surface: the tool centre moved ``tool_radius`` along ∇φ
        (the tool centre without a surface)."""
        tool = self.joints()[2]
        if self.surface is None:
            return tool
        nx, nz = self.surface.normal_at(*tool)
        return tool[0] + self.tool_radius * nx, tool[1] + self.tool_radius * nz


class _Canvas:
    """World (m) to pixel mapping of an image ``width × height`` (supersampled)."""

    def __init__(self, width: int, height: int, reach: float) -> None:
        self.w, self.h = width * _SUPERSAMPLE, height * _SUPERSAMPLE
        self.scale = min(self.w, self.h) / (2.0 * VIEW_HALF_REACH * reach)  # px per m
        self.half_width_m = self.w / 2 / self.scale
        self.half_height_m = self.h / 2 / self.scale

    def px(self, x: float, z: float) -> tuple[float, float]:
        return self.w / 2 + self.scale * x, self.h / 2 - self.scale * z

    def length(self, metres: float, minimum_px: float = 1.0) -> float:
        return max(self.scale * metres, minimum_px * _SUPERSAMPLE)


def draw_scene(scene: Scene, width: int = 640, height: int = 480) -> np.ndarray:
    """RGB image (``height``, ``width``, 3) uint8 of ``scene`` (see the module docstring)."""
    from PIL import Image, ImageDraw

    width, height = int(width), int(height)
    if width < 16 or height < 16:
        raise ValueError(f"image size must be at least 16 x 16 pixels, got {width} x {height}")
    canvas = _Canvas(width, height, scene.reach)
    image = Image.new("RGB", (canvas.w, canvas.h), _BACKGROUND)
    draw = ImageDraw.Draw(image)
    if scene.surface is not None:
        _draw_surface(draw, canvas, scene.surface, scene.tool_radius, _SURFACE, filled=True)
    if scene.guide is not None:
        _draw_surface(draw, canvas, scene.guide, 0.0, _GROWTH, filled=False)
    _draw_path(draw, canvas, scene)
    _draw_arm(draw, canvas, scene)
    _draw_forces(draw, canvas, scene)
    _draw_caption(draw, canvas, scene.caption)
    image = image.resize((width, height), Image.Resampling.BOX)  # the mean of each 2 × 2 block
    return np.asarray(image, dtype=np.uint8)


def grown_surface(surface: Constraint, growth: float) -> Constraint:
    """The surface ``φ + growth = 0`` of ``surface`` (``growth`` m in front of it, on the robot's side),
    as a constraint of offset 0 (what :class:`Scene` draws as ``guide``)."""
    if isinstance(surface, PlaneConstraint):
        return PlaneConstraint(dependent_joint=surface.dependent_joint, offset=0.0, normal=surface.normal,
                               distance=surface.distance - growth)
    if isinstance(surface, CircleConstraint):
        return CircleConstraint(dependent_joint=surface.dependent_joint, offset=0.0, radius=surface.radius + growth)
    raise TypeError(f"cannot draw a {type(surface).__name__}")


def _draw_surface(draw, canvas: _Canvas, surface: Constraint, tool_radius: float, colour, filled: bool) -> None:
    """A plane's face (filled: the solid behind it) or a circle's disc, ``tool_radius`` beyond φ = 0."""
    width = int(canvas.length(0.006, 2))
    if isinstance(surface, PlaneConstraint):
        (nx, nz), c = surface.normal, surface.distance + tool_radius
        tx, tz = -nz, nx
        span = 4.0 * (canvas.half_width_m + canvas.half_height_m)
        a = (c * nx + span * tx, c * nz + span * tz)
        b = (c * nx - span * tx, c * nz - span * tz)
        if filled:
            depth = span
            far = [(b[0] + depth * nx, b[1] + depth * nz), (a[0] + depth * nx, a[1] + depth * nz)]
            draw.polygon([canvas.px(*p) for p in (a, b, *far)], fill=(225, 225, 230))
            draw.line([canvas.px(*a), canvas.px(*b)], fill=colour, width=width)
        else:
            _dashed(draw, [canvas.px(*a), canvas.px(*b)], colour, width, canvas.length(0.03))
    elif isinstance(surface, CircleConstraint):
        r = canvas.length(surface.radius - tool_radius)
        cx, cz = canvas.px(0.0, 0.0)
        box = [cx - r, cz - r, cx + r, cz + r]
        if filled:
            draw.ellipse(box, fill=(225, 225, 230), outline=colour, width=width)
        else:
            draw.ellipse(box, outline=colour, width=max(1, width // 2))
    else:
        raise TypeError(f"cannot draw a {type(surface).__name__}")


def _dashed(draw, ends, colour, width: int, dash_px: float) -> None:
    (x0, y0), (x1, y1) = ends
    length = math.hypot(x1 - x0, y1 - y0)
    n = max(int(length / dash_px), 1)
    for i in range(0, n, 2):
        s, e = i / n, min((i + 1) / n, 1.0)
        draw.line([(x0 + s * (x1 - x0), y0 + s * (y1 - y0)), (x0 + e * (x1 - x0), y0 + e * (y1 - y0))],
                  fill=colour, width=width)


def _draw_path(draw, canvas: _Canvas, scene: Scene) -> None:
    points = [canvas.px(float(x), float(z)) for x, z in np.asarray(scene.path, dtype=float)]
    if len(points) > 1:
        draw.line(points, fill=_PATH, width=int(canvas.length(0.004, 1.5)), joint="curve")
    r = canvas.length(0.025, 3)
    tx, tz = canvas.px(*scene.target)
    draw.ellipse([tx - r, tz - r, tx + r, tz + r], outline=_PATH, width=max(2, int(r / 3)))


def _draw_arm(draw, canvas: _Canvas, scene: Scene) -> None:
    base, elbow, tool = (canvas.px(*p) for p in scene.joints())
    draw.line([base, elbow, tool], fill=_LINK, width=int(canvas.length(0.04, 3)), joint="curve")
    for centre, radius in ((base, 0.045), (elbow, 0.035)):
        r = canvas.length(radius, 3)
        draw.ellipse([centre[0] - r, centre[1] - r, centre[0] + r, centre[1] + r], fill=_JOINT)
    r = canvas.length(scene.tool_radius, 3)
    draw.ellipse([tool[0] - r, tool[1] - r, tool[0] + r, tool[1] + r], fill=_TOOL)


def _draw_forces(draw, canvas: _Canvas, scene: Scene) -> None:
    """The sensed and the desired force on the tool, side by side from the contact point."""
    start = scene.contact_point()
    metres_per_newton = ARROW_REACH_FRACTION * scene.reach / scene.force_scale
    if scene.contact:
        r = canvas.length(0.012, 3)
        cx, cz = canvas.px(*start)
        draw.ellipse([cx - r, cz - r, cx + r, cz + r], fill=_CONTACT)
    arrows = [(scene.force, _SENSED)]
    across = (0.0, 0.0)  # pixel offset of the sensed arrow; the desired one is shifted the other way
    if scene.desired_force is not None:
        arrows.append((scene.desired_force, _DESIRED))
        dx, dz = scene.desired_force
        norm = math.hypot(dx, dz)
        if norm > 0:  # along the surface tangent: the arrows stand side by side
            side = 0.5 * canvas.length(0.035, 4)
            across = (side * dz / norm, side * dx / norm)  # perpendicular to it, in pixel axes
    for i, (force, colour) in enumerate(arrows):
        fx, fz = force
        magnitude = math.hypot(fx, fz)
        length = magnitude * metres_per_newton * canvas.scale
        if not math.isfinite(length) or length < 2 * _SUPERSAMPLE:
            continue
        ux, uz = fx / magnitude, fz / magnitude
        sign = 1.0 if i == 0 else -1.0
        sx, sz = canvas.px(*start)
        sx, sz = sx + sign * across[0], sz + sign * across[1]
        _arrow(draw, (sx, sz), (sx + ux * length, sz - uz * length), colour, int(canvas.length(0.008, 2)))


def _arrow(draw, start, end, colour, width: int) -> None:
    draw.line([start, end], fill=colour, width=width)
    dx, dy = end[0] - start[0], end[1] - start[1]
    length = math.hypot(dx, dy)
    head = min(0.35 * length, 6.0 * width)
    ux, uy = dx / length, dy / length
    left = (end[0] - head * ux + 0.5 * head * uy, end[1] - head * uy - 0.5 * head * ux)
    right = (end[0] - head * ux - 0.5 * head * uy, end[1] - head * uy + 0.5 * head * ux)
    draw.polygon([end, left, right], fill=colour)


@functools.lru_cache(maxsize=8)
def _font(size: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


def _caption_lines(draw, height: int, lines: Sequence[str]) -> int:
    """The caption ``lines`` at the top left of a picture ``height`` pixels high; returns the font size."""
    size = max(int(height / 26), 8)
    font = _font(size)
    y = 0.5 * size
    for line in lines:
        draw.text((0.6 * size, y), line, fill=_TEXT, font=font)
        y += 1.25 * size
    return size


def draw_caption(image: np.ndarray, lines: Sequence[str]) -> np.ndarray:
    """``image`` (RGB, uint8, ``(height, width, 3)``) with the caption ``lines`` written at its top left, in
    the size and colour of the planar pictures' captions (a new array)."""
    from PIL import Image, ImageDraw

    picture = Image.fromarray(np.ascontiguousarray(image, dtype=np.uint8))
    _caption_lines(ImageDraw.Draw(picture), picture.height, lines)
    return np.asarray(picture)


def _draw_caption(draw, canvas: _Canvas, lines: tuple[str, ...]) -> None:
    """The caption lines at the top left and the colour legend at the bottom left."""
    size = _caption_lines(draw, canvas.h, lines)
    font = _font(size)
    x, y = 0.6 * size, canvas.h - 1.6 * size
    for label, colour in (("sensed force", _SENSED), ("desired force", _DESIRED), ("desired path", _PATH)):
        draw.line([(x, y + 0.55 * size), (x + 1.5 * size, y + 0.55 * size)], fill=colour, width=max(size // 6, 2))
        x += 1.9 * size
        draw.text((x, y), label, fill=_TEXT, font=font)
        x += draw.textlength(label, font=font) + 1.2 * size


__all__ = ["ARROW_REACH_FRACTION", "VIEW_HALF_REACH", "Scene", "draw_caption", "draw_scene", "grown_surface"]
