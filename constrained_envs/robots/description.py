"""A URDF arm's parameters from its robot YAML (``configs/robots/<name>.yaml``), and the URDF they make.

The robot YAML is the one source of an arm's parameters: the URDF it names
(a file inside a Python package's data, e.g. pybullet_data's Panda) gives the
link tree and meshes; the YAML gives every link's mass, centre of mass and
inertia tensor (with its literature source), the joints to weld, the limits,
the viscous joint friction, the rigid sphere tool and the force/torque sensor
joint. :func:`robot_urdf` writes the URDF that both the simulator and the
model load: every ``<inertial>`` replaced by the YAML's (a link of the URDF
the YAML does not list is a ``ValueError``, so no placeholder inertia of the
source file can reach a simulation), the welded joints made ``fixed`` at
their opening, every link's collision shape removed (the tool sphere is the
arm's only collision shape), mesh paths made absolute, and the tool link
added. Units SI; frames those of the URDF's links. Imports numpy, yaml and
pydantic only (no simulator, no pinocchio).
"""

from __future__ import annotations

import importlib.util
import math
import os
import xml.etree.ElementTree as ET
from functools import cached_property
from typing import Annotated, Any

import numpy as np
from pydantic import PlainValidator, model_validator
from pydantic_core import PydanticCustomError

from constrained_envs.config_files import read_packaged
from constrained_envs.schema import StrictModel, name, real, validate

#: Name of the tool link and of the fixed joint that carries it.
TOOL_LINK = "tool"
TOOL_JOINT = "tool_joint"
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _floats(value: Any) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value):
        raise PydanticCustomError("config", "must be {allowed}, got {got}",
                                  {"allowed": "a list of finite numbers", "got": repr(value)[:80]})
    return tuple(float(v) for v in value)


def _names(value: Any) -> tuple[str, ...]:
    if not isinstance(value, (list, tuple)) or not value or not all(isinstance(v, str) and v for v in value):
        raise PydanticCustomError("config", "must be {allowed}, got {got}",
                                  {"allowed": "a non-empty list of names", "got": repr(value)[:80]})
    return tuple(value)


Floats = Annotated[tuple[float, ...], PlainValidator(_floats)]
Names = Annotated[tuple[str, ...], PlainValidator(_names)]


class UrdfSource(StrictModel):
    """Where the source URDF lives: ``path`` inside the installed Python package ``package``."""

    package: name()
    path: name()


class Kinematics(StrictModel):
    """Published modified-DH kinematics (m, rad): per joint ``a``, ``d``, ``alpha``; the flange offset."""

    a: Floats
    d: Floats
    alpha: Floats
    d_flange: real(0.0, 10.0, unit="m")


class Limits(StrictModel):
    """Per-joint limits: positions (rad), speeds (rad/s), torques (N m)."""

    position_lower: Floats
    position_upper: Floats
    velocity: Floats
    torque: Floats


class LinkInertial(StrictModel):
    """One link's inertial parameters: ``mass`` (kg), ``com`` (m, link frame), ``inertia``
    ``[xx, xy, xz, yy, yz, zz]`` (kg m², about the centre of mass) and where they come from."""

    source: name()
    mass: real(0.0, 1e3, unit="kg")
    com: Floats
    inertia: Floats

    @model_validator(mode="after")
    def _shapes(self) -> LinkInertial:
        if len(self.com) != 3 or len(self.inertia) != 6:
            raise ValueError(f"com needs 3 entries and inertia 6, got {len(self.com)} and {len(self.inertia)}")
        if self.mass == 0.0 and any(self.inertia):
            raise ValueError("a massless link must have a zero inertia")
        if self.mass > 0.0 and np.linalg.eigvalsh(inertia_matrix(self.inertia)).min() <= 0.0:
            raise ValueError(f"inertia {self.inertia} is not positive definite")
        return self


class Tool(StrictModel):
    """The rigid sphere tool: ``parent`` link, centre ``position`` (m, parent frame), ``radius`` (m), ``mass`` (kg)."""

    parent: name()
    position: Floats
    radius: real(0.0, 1.0, low_open=True, unit="m")
    mass: real(0.0, 100.0, low_open=True, unit="kg")


class RobotDescription(StrictModel):
    """A robot YAML (module docstring); every field required."""

    name: name()
    urdf: UrdfSource
    base_link: name()
    arm_joints: Names
    fixed_joints: dict[str, Annotated[float, PlainValidator(lambda v: _floats([v])[0])]]
    gravity: real(0.0, 100.0, unit="m/s^2")
    kinematics: Kinematics
    limits: Limits
    friction: Floats
    inertial: dict[str, LinkInertial]
    tool: Tool
    sensor_joint: name()

    @model_validator(mode="after")
    def _lengths(self) -> RobotDescription:
        n = len(self.arm_joints)
        per_joint = {"kinematics.a": self.kinematics.a, "kinematics.d": self.kinematics.d,
                     "kinematics.alpha": self.kinematics.alpha, "friction": self.friction,
                     **{f"limits.{k}": v for k, v in self.limits.model_dump().items()}}
        for field, values in per_joint.items():
            if len(values) != n:
                raise ValueError(f"{field} needs {n} entries (one per arm joint), got {len(values)}")
        if any(lo >= hi for lo, hi in zip(self.limits.position_lower, self.limits.position_upper)):
            raise ValueError("limits.position_lower must be below limits.position_upper")
        if min(self.limits.torque) <= 0 or min(self.limits.velocity) <= 0 or min(self.friction) < 0:
            raise ValueError("limits.torque and limits.velocity must be > 0, friction >= 0")
        if len(self.tool.position) != 3:
            raise ValueError("tool.position needs 3 entries")
        return self

    @property
    def n(self) -> int:
        return len(self.arm_joints)

    @cached_property
    def source_path(self) -> str:
        """Absolute path of the source URDF (``ValueError`` when its package is not installed)."""
        spec = importlib.util.find_spec(self.urdf.package)
        if spec is None or not spec.submodule_search_locations:
            raise ValueError(f"robot {self.name!r}: the URDF's package {self.urdf.package!r} is not installed")
        path = os.path.join(list(spec.submodule_search_locations)[0], self.urdf.path)
        if not os.path.isfile(path):
            raise ValueError(f"robot {self.name!r}: no URDF at {path}")
        return path


def inertia_matrix(six: tuple[float, ...]) -> np.ndarray:
    """The symmetric 3×3 tensor of ``[xx, xy, xz, yy, yz, zz]``."""
    xx, xy, xz, yy, yz, zz = six
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def load_description(robot: str) -> RobotDescription:
    """The validated robot YAML ``configs/robots/<robot>.yaml`` (``ValueError`` naming the file or field)."""
    return validate(RobotDescription, read_packaged("robots", robot), f"configs/robots/{robot}.yaml")


def robot_urdf(desc: RobotDescription) -> str:
    """The URDF text of ``desc`` (module docstring): the source URDF with the YAML applied."""
    tree = ET.parse(desc.source_path)
    root = tree.getroot()
    mesh_dir = os.path.dirname(desc.source_path)
    links = {link.get("name"): link for link in root.findall("link")}
    missing = sorted(set(links) - set(desc.inertial))
    if missing:
        raise ValueError(f"robot {desc.name!r}: the YAML gives no inertial for link(s) {missing} of "
                         f"{desc.urdf.path} (their values there are placeholders)")
    unknown = sorted(set(desc.inertial) - set(links))
    if unknown:
        raise ValueError(f"robot {desc.name!r}: inertial for link(s) {unknown} that {desc.urdf.path} does not have")
    for link_name, link in links.items():
        for old in link.findall("inertial") + link.findall("collision") + link.findall("contact"):
            link.remove(old)
        link.insert(0, _inertial_element(desc.inertial[link_name].mass, desc.inertial[link_name].com,
                                         desc.inertial[link_name].inertia))
        for mesh in link.iter("mesh"):
            mesh.set("filename", os.path.join(mesh_dir, mesh.get("filename").removeprefix("package://")))
    joints = {j.get("name"): j for j in root.findall("joint")}
    for joint_name in (*desc.arm_joints, *desc.fixed_joints, desc.sensor_joint):
        if joint_name not in joints:
            raise ValueError(f"robot {desc.name!r}: {desc.urdf.path} has no joint {joint_name!r}")
    for joint_name, opening in desc.fixed_joints.items():
        _weld(joints[joint_name], opening)
    if desc.tool.parent not in links:
        raise ValueError(f"robot {desc.name!r}: tool.parent {desc.tool.parent!r} is not a link of {desc.urdf.path}")
    _add_tool(root, desc.tool)
    return ET.tostring(root, encoding="unicode")


def _inertial_element(mass: float, com: tuple[float, ...], six: tuple[float, ...]) -> ET.Element:
    inertial = ET.Element("inertial")
    ET.SubElement(inertial, "origin", xyz=" ".join(repr(c) for c in com), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(mass))
    ET.SubElement(inertial, "inertia", {k: repr(v) for k, v in zip(INERTIA_KEYS, six)})
    return inertial


def _weld(joint: ET.Element, opening: float) -> None:
    """Make a prismatic joint fixed at ``opening`` (m along its axis)."""
    if joint.get("type") != "prismatic":
        raise ValueError(f"fixed_joints: joint {joint.get('name')!r} is {joint.get('type')}, not prismatic")
    axis = np.array([float(v) for v in joint.find("axis").get("xyz").split()])
    origin = joint.find("origin")
    xyz = np.array([float(v) for v in origin.get("xyz").split()]) + opening * axis
    origin.set("xyz", " ".join(repr(float(v)) for v in xyz))
    joint.set("type", "fixed")
    for tag in ("axis", "limit", "mimic", "dynamics", "safety_controller"):
        for child in joint.findall(tag):
            joint.remove(child)


def _add_tool(root: ET.Element, tool: Tool) -> None:
    """A sphere link (solid, uniform: I = 2/5 m r²) on a fixed joint at the tool position."""
    link = ET.SubElement(root, "link", name=TOOL_LINK)
    moment = 0.4 * tool.mass * tool.radius ** 2
    link.append(_inertial_element(tool.mass, (0.0, 0.0, 0.0), (moment, 0.0, 0.0, moment, 0.0, moment)))
    for tag in ("visual", "collision"):
        shape = ET.SubElement(link, tag)
        ET.SubElement(ET.SubElement(shape, "geometry"), "sphere", radius=repr(tool.radius))
        if tag == "visual":
            ET.SubElement(ET.SubElement(shape, "material", name="tool"), "color", rgba="0.9 0.3 0.1 1")
    joint = ET.SubElement(root, "joint", name=TOOL_JOINT, type="fixed")
    ET.SubElement(joint, "parent", link=tool.parent)
    ET.SubElement(joint, "child", link=TOOL_LINK)
    ET.SubElement(joint, "origin", xyz=" ".join(repr(c) for c in tool.position), rpy="0 0 0")


def mass_beyond(desc: RobotDescription, joint_name: str) -> float:
    """Total mass (kg) of the links beyond ``joint_name`` in the URDF of ``desc`` (the tool included)."""
    root = ET.parse(desc.source_path).getroot()
    children: dict[str, list[str]] = {}
    child_of = {}
    for j in root.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j.find("child").get("link"))
        child_of[j.get("name")] = j.find("child").get("link")
    children.setdefault(desc.tool.parent, []).append(TOOL_LINK)
    masses = {k: v.mass for k, v in desc.inertial.items()} | {TOOL_LINK: desc.tool.mass}
    total, stack = 0.0, [child_of[joint_name]]
    while stack:
        link = stack.pop()
        total += masses[link]
        stack.extend(children.get(link, []))
    return total


__all__ = ["INERTIA_KEYS", "TOOL_JOINT", "TOOL_LINK", "RobotDescription", "inertia_matrix", "load_description",
           "mass_beyond", "robot_urdf"]
