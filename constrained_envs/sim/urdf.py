"""URDF of the planar 2-link arm, generated from :class:`ArmParams`.

Simulator and model agree by construction: the URDF is written from the same
parameters the numpy model uses.

Frames (SPEC §1, §6): the motion plane is the world x-z plane, joint 1 sits at
the world origin and both joint axes point along world ``(0, -1, 0)``, so a
positive ``q1`` turns the x-axis toward +z and the tool centre is
``p = (l1 c1 + l2 c12, l1 s1 + l2 s12) = (world x, world z)``. Every link frame
has its x-axis along the link.

Links: ``base`` (fixed, massless, visual only), ``link1`` and ``link2``
(revolute, *visual shapes only*, no collision shape) and ``tool`` on a fixed
joint at the tip of link 2 with a sphere collision shape: the tool is the only
part that touches anything. The model folds the tool into link 2 (``m2``,
``lc2``, ``I2`` are link 2 *with* its tool); :func:`split_link2` splits them so
that link 2 and the tool together have exactly the model's mass, centre of mass
and inertia about the centre of mass. The default tool mass is 0, which PyBullet
accepts (then link 2 carries the model's values unchanged and the force/torque
sensor on the tool joint reads exactly minus the contact force).

Inertia tensors are diagonal in the link frame: ``iyy`` (about the joint axis)
is the model's ``I``; ``izz = I`` and ``ixx = 0.01 I`` complete a valid
(triangle-inequality) thin-rod tensor. They do not enter planar motion.
Zero inertia (point-mass links) is written as all zeros and is accepted by
PyBullet with ``URDF_USE_INERTIA_FROM_FILE``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from constrained_envs.model.params import ArmParams

#: Names of the generated joints, in PyBullet joint-index order.
JOINT_NAMES = ("joint1", "joint2", "tool_joint")

#: Visual radius (m) of the link cylinders and of the base.
LINK_VISUAL_RADIUS = 0.03

_ROD_AXIAL_FRACTION = 0.01


@dataclass(frozen=True)
class Link2Split:
    """Link 2 without its tool, and the tool, whose sum is the model's link 2.

    ``com`` is the centre-of-mass distance from joint 2 along link 2 (m);
    ``inertia`` is about each body's own centre of mass (kg m²). The tool's
    centre of mass is at ``l2`` (the tool centre).
    """

    mass: float
    com: float
    inertia: float
    tool_mass: float


def split_link2(params: ArmParams, tool_mass: float = 0.0) -> Link2Split:
    """Split the model's link 2 (tool folded in) into link 2 proper and a tool of ``tool_mass``.

    Exact: masses add to ``m2``, the combined centre of mass is at ``lc2`` and the
    combined inertia about it is ``I2`` (parallel-axis theorem). Raises
    ``ValueError`` when the tool is too heavy for that (negative link-2 mass or
    inertia).
    """
    if not math.isfinite(tool_mass) or tool_mass < 0:
        raise ValueError(f"tool_mass must be finite and >= 0, got {tool_mass}")
    m2, lc2, I2, l2 = params.m2, params.lc2, params.I2, params.l2
    if tool_mass == 0.0:
        return Link2Split(mass=m2, com=lc2, inertia=I2, tool_mass=0.0)
    mass = m2 - tool_mass
    if mass <= 0:
        raise ValueError(f"tool_mass {tool_mass} kg must be smaller than m2 = {m2} kg")
    com = (m2 * lc2 - tool_mass * l2) / mass
    inertia = I2 - mass * (com - lc2) ** 2 - tool_mass * (l2 - lc2) ** 2
    if inertia < -1e-12:
        raise ValueError(
            f"tool_mass {tool_mass} kg at l2 = {l2} m needs more than the model's "
            f"I2 = {I2} kg m² about the link-2 centre of mass; use a lighter tool"
        )
    return Link2Split(mass=mass, com=com, inertia=max(inertia, 0.0), tool_mass=tool_mass)


def _f(x: float) -> str:
    return repr(float(x))


def _inertial(mass: float, com_x: float, inertia: float) -> str:
    ixx = _ROD_AXIAL_FRACTION * inertia
    return (
        "    <inertial>\n"
        f'      <origin xyz="{_f(com_x)} 0 0" rpy="0 0 0"/>\n'
        f'      <mass value="{_f(mass)}"/>\n'
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(inertia)}" iyz="0" '
        f'izz="{_f(inertia)}"/>\n'
        "    </inertial>\n"
    )


def _rod_visual(length: float, rgba: str, material: str) -> str:
    # URDF cylinders lie along local z; pitch by +90 deg puts them along the link x-axis.
    return (
        "    <visual>\n"
        f'      <origin xyz="{_f(length / 2)} 0 0" rpy="0 {_f(math.pi / 2)} 0"/>\n'
        f'      <geometry><cylinder radius="{_f(LINK_VISUAL_RADIUS)}" length="{_f(length)}"/>'
        "</geometry>\n"
        f'      <material name="{material}"><color rgba="{rgba}"/></material>\n'
        "    </visual>\n"
    )


def _joint(name: str, kind: str, parent: str, child: str, x: float | None) -> str:
    """A joint ``x`` m along the parent's x-axis (``None``: at its origin); a ``continuous`` one turns
    about −y (counter-clockwise in the motion plane ``(x, z)``)."""
    axis = '    <axis xyz="0 -1 0"/>\n' if kind == "continuous" else ""
    return (f'  <joint name="{name}" type="{kind}">\n'
            f'    <parent link="{parent}"/>\n'
            f'    <child link="{child}"/>\n'
            f'    <origin xyz="{"0" if x is None else _f(x)} 0 0" rpy="0 0 0"/>\n'
            + axis + "  </joint>\n")


def _base_link() -> str:
    return (
        '  <link name="base">\n'
        + _inertial(0.0, 0.0, 0.0)
        + "    <visual>\n"
        '      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>\n'
        f'      <geometry><cylinder radius="{_f(1.6 * LINK_VISUAL_RADIUS)}" length="0.08"/>'
        "</geometry>\n"
        '      <material name="base_grey"><color rgba="0.3 0.3 0.3 1"/></material>\n'
        "    </visual>\n"
        "  </link>\n"
    )


def _tool_link(radius: float, mass: float) -> str:
    """The tool: a sphere of ``radius`` (m) that collides, with a point mass ``mass`` (kg)."""
    r = _f(radius)
    return (
        '  <link name="tool">\n'
        + _inertial(mass, 0.0, 0.0)
        + "    <visual>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <geometry><sphere radius="{r}"/></geometry>\n'
        '      <material name="tool_red"><color rgba="0.9 0.1 0.1 1"/></material>\n'
        "    </visual>\n"
        "    <collision>\n"
        '      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <geometry><sphere radius="{r}"/></geometry>\n'
        "    </collision>\n"
        "  </link>\n"
    )


def arm_urdf(
    params: ArmParams, tool_radius: float = 0.01, tool_mass: float = 0.0,
    payload_position: float | None = None,
) -> str:
    """URDF text of the arm (see module docstring for frames and links).

    ``payload_position`` (m, along link 2 from joint 2) adds a massless
    ``payload`` link on a fixed joint (``payload_joint``, index 3) of link 2 at
    that distance; :meth:`ArmSimulation.set_payload_mass` gives it a point mass.
    ``None`` (default) writes the arm without it.
    """
    if not math.isfinite(tool_radius) or tool_radius <= 0:
        raise ValueError(f"tool_radius must be finite and > 0, got {tool_radius}")
    if payload_position is not None and not (math.isfinite(payload_position) and payload_position >= 0):
        raise ValueError(f"payload_position must be finite and >= 0 (m), got {payload_position}")
    s = split_link2(params, tool_mass)
    return (
        '<?xml version="1.0"?>\n'
        '<robot name="planar_arm">\n'
        + _base_link()
        + _joint("joint1", "continuous", "base", "link1", None)
        + '  <link name="link1">\n'
        + _inertial(params.m1, params.lc1, params.I1)
        + _rod_visual(params.l1, "0.2 0.4 0.8 1", "link1_blue")
        + "  </link>\n"
        + _joint("joint2", "continuous", "link1", "link2", params.l1)
        + '  <link name="link2">\n'
        + _inertial(s.mass, s.com, s.inertia)
        + _rod_visual(params.l2, "0.2 0.7 0.4 1", "link2_green")
        + "  </link>\n"
        + _joint("tool_joint", "fixed", "link2", "tool", params.l2)
        + _tool_link(tool_radius, s.tool_mass)
        + (_payload_urdf(payload_position) if payload_position is not None else "")
        + "</robot>\n"
    )


def _payload_urdf(position: float) -> str:
    """A massless point-mass link on a fixed joint of link 2, ``position`` m from joint 2."""
    return (
        _joint("payload_joint", "fixed", "link2", "payload", position)
        + '  <link name="payload">\n'
        + _inertial(0.0, 0.0, 0.0)
        + "  </link>\n"
    )
