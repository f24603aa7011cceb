"""A planar (sagittal) multibody robot described in TOML: schema, loader, checks.

World frame: x forward, z up.  A pitch angle theta > 0 leans a frame forward
(Kimura's psi): a vector (a_x, a_z) in a frame of pitch theta is, in the
world, (cos th a_x + sin th a_z, -sin th a_x + cos th a_z).

Keys and their units (every one is checked; an unknown key is an error):

    [robot]
      name      str               C prefix of the emitted module (lower-case identifier)
      gravity   m/s^2      > 0    gravity, acting along -z

    [[body]]                      one per rigid body
      name      str               identifier
      mass      kg         > 0
      com       [m, m]            CoM (x, z) in the body frame
      inertia   kg m^2     > 0    pitch inertia about the CoM
      length    m          > 0    optional: the link's length; defines the point
                                  "distal" = (0, -length) (a limb hanging from its joint)
      points    {name = [m, m]}   optional: named points (x, z) in the body frame

    [[joint]]                     one per body: the body's joint to its parent
      name      str
      parent    str               a body name or "world"
      child     str               a body name
      type      str or [str]      "revolute" (pitch), "prismatic_x", "prismatic_z"
                                  (along the parent's axes), "wheel" (a wheel of
                                  `radius` rolling without slip on the floor z = 0:
                                  pitch q and forward travel radius q; parent "world");
                                  a list chains several (e.g. a floating base
                                  ["prismatic_x", "prismatic_z", "revolute"])
      q         str or [str]      generalized coordinate name(s), one per type:
                                  rad for revolute/wheel, m for prismatic;
                                  the child's pitch = parent pitch + the revolute angles
      origin    [m, m] or str     optional (default [0, 0]): the joint in the parent frame
                                  at q = 0, or the name of a parent point ("distal", ...)
      radius    m          > 0    wheel only: rolling radius
      damping   N m s/rad or N s/m  >= 0, optional (default 0): viscous damping of each
                                  coordinate (Rayleigh D = 1/2 c q'^2), a number or a list
      absolute  bool              optional, revolute alone: q is the child's pitch in the world
                                  (as Kimura's psi) instead of relative to the parent; damping,
                                  transmission and actuator then act on the relative angle
                                  q - parent pitch
      gear_ratio      -     > 0   optional transmission: motor angle = gear_ratio q
      rotor_inertia   kg m^2 >= 0 optional: rotor inertia, kinetic energy
                                  1/2 rotor_inertia gear_ratio^2 q'^2 as Kimura (7)

    [[actuator]]
      name      str
      q         str               the coordinate it drives; input u is the motor torque
                                  [N m] (generalized force gear_ratio u) when the joint has
                                  a transmission, else the joint torque/force [N m or N]

    [reference]                   the reference pose: coordinate = value (rad or m);
                                  coordinates not named are 0; M must be regular there

Errors are :class:`derive.params.ParamError` with one line naming file, key,
value and what is allowed (derive/generate.py exits 2 and writes nothing).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..params import Key, ParamError, check_value, nonnegative, positive, read_toml

JOINT_TYPES = ("revolute", "prismatic_x", "prismatic_z", "wheel")
IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

ROBOT_SCHEMA = {
    "name": Key("", "C prefix of the emitted module", kind="str"),
    "gravity": positive("m/s^2", "gravity along -z"),
}
BODY_KEYS = {
    "mass": positive("kg", "body mass"),
    "inertia": positive("kg m^2", "pitch inertia about the CoM"),
    "length": positive("m", "link length (point 'distal' = (0, -length))"),
}
JOINT_KEYS = {
    "radius": positive("m", "wheel rolling radius"),
    "damping": nonnegative("N m s/rad or N s/m", "viscous damping"),
    "gear_ratio": positive("-", "transmission ratio"),
    "rotor_inertia": nonnegative("kg m^2", "rotor inertia, Kimura (7)"),
}
BODY_ALLOWED = ("name", "mass", "com", "inertia", "length", "points")
JOINT_ALLOWED = ("name", "parent", "child", "type", "q", "origin", "radius", "damping",
                 "gear_ratio", "rotor_inertia", "absolute")
ACTUATOR_ALLOWED = ("name", "q")
SECTIONS = ("robot", "body", "joint", "actuator", "reference")


@dataclass(frozen=True)
class Body:
    name: str
    mass: float
    com: tuple[float, float]
    inertia: float
    points: dict[str, tuple[float, float]]
    length: float | None = None


@dataclass(frozen=True)
class Joint:
    name: str
    parent: str
    child: str
    types: tuple[str, ...]
    coords: tuple[str, ...]
    origin: tuple[float, float]
    damping: tuple[float, ...]
    radius: float | None = None
    gear_ratio: float | None = None
    rotor_inertia: float = 0.0
    origin_point: str | None = None   # the parent point the origin names, if any
    absolute: bool = False            # revolute: q is the world pitch of the child


@dataclass(frozen=True)
class Actuator:
    name: str
    coord: str
    gain: float     # generalized force per unit input (the gear ratio, or 1)


@dataclass(frozen=True)
class Description:
    path: Path
    name: str
    gravity: float
    bodies: tuple[Body, ...]        # parents before children
    joints: tuple[Joint, ...]       # joints[i] places bodies[i]
    actuators: tuple[Actuator, ...]
    reference: dict[str, float] = field(default_factory=dict)

    @property
    def coords(self) -> list[str]:
        """Generalized coordinates in the order of the joints (file order)."""
        return [c for j in self.joints_in_file_order for c in j.coords]

    joints_in_file_order: tuple[Joint, ...] = ()

    def body(self, name: str) -> Body:
        return next(b for b in self.bodies if b.name == name)

    @property
    def floating(self) -> bool:
        """A floating base: the root joint is prismatic_x + prismatic_z + revolute from the world."""
        return any(j.parent == "world" and {"prismatic_x", "prismatic_z", "revolute"} <= set(j.types)
                   for j in self.joints)

    def q_reference(self) -> list[float]:
        return [self.reference.get(c, 0.0) for c in self.coords]


def _err(path, key, value, reason, allowed) -> ParamError:
    return ParamError(f"{path}: key '{key}': value {value!r} {reason}; allowed: {allowed}")


def _ident(path, key, value) -> str:
    if not isinstance(value, str) or not IDENT.match(value):
        raise _err(path, key, value, "is not an identifier", "a name of letters, digits and _")
    return value


def _vec2(path, key, value) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise _err(path, key, value, "has the wrong type", "a list of two finite numbers [m, m]")
    k = Key("m", "coordinate")
    return (check_value(path, key, k, value[0]), check_value(path, key, k, value[1]))


def _unknown(path, prefix, table, allowed):
    if not isinstance(table, dict):
        raise _err(path, prefix, table, "has the wrong type", "a table")
    for k in table:
        if k not in allowed:
            raise ParamError(f"{path}: key '{prefix}.{k}': unknown key; allowed keys: {', '.join(allowed)}")


def _required(path, prefix, table, name):
    if name not in table:
        raise ParamError(f"{path}: key '{prefix}.{name}': missing")
    return table[name]


def _list_of(path, key, value, n=None) -> list:
    vals = value if isinstance(value, list) else [value]
    if n is not None and len(vals) != n:
        raise _err(path, key, value, f"has {len(vals)} entries", f"one per joint type ({n})")
    return vals


def parse(path: Path, data: dict[str, Any]) -> Description:
    for sec in data:
        if sec not in SECTIONS:
            raise ParamError(f"{path}: key '{sec}': unknown section; allowed: {', '.join(SECTIONS)}")
    robot = _required(path, "", data, "robot") if "robot" in data else None
    if robot is None:
        raise ParamError(f"{path}: key 'robot': missing section")
    _unknown(path, "robot", robot, tuple(ROBOT_SCHEMA))
    name = _ident(path, "robot.name", _required(path, "robot", robot, "name"))
    gravity = check_value(path, "robot.gravity", ROBOT_SCHEMA["gravity"], _required(path, "robot", robot, "gravity"))

    bodies: dict[str, Body] = {}
    for i, b in enumerate(data.get("body", [])):
        pre = f"body[{i}]"
        if not isinstance(b, dict):
            raise _err(path, pre, b, "has the wrong type", "a [[body]] table")
        bname = _ident(path, f"{pre}.name", _required(path, pre, b, "name"))
        if bname in bodies or bname == "world":
            raise _err(path, f"{pre}.name", bname, "is not unique", "a new body name other than 'world'")
        pre = f"body.{bname}"
        _unknown(path, pre, b, BODY_ALLOWED)
        mass = check_value(path, f"{pre}.mass", BODY_KEYS["mass"], _required(path, pre, b, "mass"))
        inertia = check_value(path, f"{pre}.inertia", BODY_KEYS["inertia"], _required(path, pre, b, "inertia"))
        com = _vec2(path, f"{pre}.com", _required(path, pre, b, "com"))
        points = {}
        length = None
        if "length" in b:
            length = check_value(path, f"{pre}.length", BODY_KEYS["length"], b["length"])
            points["distal"] = (0.0, -length)
        pts = b.get("points", {})
        if not isinstance(pts, dict):
            raise _err(path, f"{pre}.points", pts, "has the wrong type", "a table name = [x, z] [m]")
        for pn, pv in pts.items():
            _ident(path, f"{pre}.points", pn)
            if pn in points:
                raise _err(path, f"{pre}.points.{pn}", pv, "is defined twice", "a new point name")
            points[pn] = _vec2(path, f"{pre}.points.{pn}", pv)
        bodies[bname] = Body(bname, mass, com, inertia, points, length)
    if not bodies:
        raise ParamError(f"{path}: key 'body': missing; allowed: one or more [[body]] tables")

    joints: list[Joint] = []
    coords: list[str] = []
    for i, j in enumerate(data.get("joint", [])):
        pre = f"joint[{i}]"
        if not isinstance(j, dict):
            raise _err(path, pre, j, "has the wrong type", "a [[joint]] table")
        jname = _ident(path, f"{pre}.name", _required(path, pre, j, "name"))
        pre = f"joint.{jname}"
        _unknown(path, pre, j, JOINT_ALLOWED)
        if any(x.name == jname for x in joints):
            raise _err(path, f"{pre}.name", jname, "is not unique", "a new joint name")
        parent = _required(path, pre, j, "parent")
        child = _required(path, pre, j, "child")
        if parent != "world" and parent not in bodies:
            raise _err(path, f"{pre}.parent", parent, "names no body",
                       f"'world' or one of {', '.join(bodies)}")
        if child not in bodies:
            raise _err(path, f"{pre}.child", child, "names no body", f"one of {', '.join(bodies)}")
        types = _list_of(path, f"{pre}.type", _required(path, pre, j, "type"))
        for t in types:
            if t not in JOINT_TYPES:
                raise _err(path, f"{pre}.type", t, "is an unknown joint type", ", ".join(JOINT_TYPES))
        qs = _list_of(path, f"{pre}.q", _required(path, pre, j, "q"), len(types))
        for c in qs:
            _ident(path, f"{pre}.q", c)
            if c in coords:
                raise _err(path, f"{pre}.q", c, "is not unique", "a new coordinate name")
            coords.append(c)
        origin = j.get("origin", [0.0, 0.0])
        origin_point = origin if isinstance(origin, str) else None
        if isinstance(origin, str):
            pts = bodies[parent].points if parent != "world" else {}
            if origin not in pts:
                raise _err(path, f"{pre}.origin", origin, "names no point of the parent",
                           f"[x, z] or one of {', '.join(pts) or '(no points)'}")
            origin = pts[origin]
        else:
            origin = _vec2(path, f"{pre}.origin", origin)
        damping = _list_of(path, f"{pre}.damping", j.get("damping", [0.0] * len(types)), len(types))
        damping = tuple(check_value(path, f"{pre}.damping", JOINT_KEYS["damping"], d) for d in damping)
        radius = None
        if "wheel" in types:
            radius = check_value(path, f"{pre}.radius", JOINT_KEYS["radius"], _required(path, pre, j, "radius"))
            if parent != "world" or types != ["wheel"]:
                raise _err(path, f"{pre}.parent", parent, "cannot carry a wheel",
                           "a wheel joint alone, from 'world' (it rolls on the floor z = 0)")
        elif "radius" in j:
            raise ParamError(f"{path}: key '{pre}.radius': only for type 'wheel'")
        gear = rotor = None
        if "gear_ratio" in j or "rotor_inertia" in j:
            if len(types) != 1:
                raise _err(path, f"{pre}.gear_ratio", j.get("gear_ratio"), "is not allowed here",
                           "a transmission on a joint of one coordinate")
            gear = check_value(path, f"{pre}.gear_ratio", JOINT_KEYS["gear_ratio"], _required(path, pre, j, "gear_ratio"))
            rotor = check_value(path, f"{pre}.rotor_inertia", JOINT_KEYS["rotor_inertia"], j.get("rotor_inertia", 0.0))
        absolute = j.get("absolute", False)
        if not isinstance(absolute, bool) or (absolute and types != ["revolute"]):
            raise _err(path, f"{pre}.absolute", absolute, "is not allowed here",
                       "true or false, true only for a joint of type 'revolute' alone")
        joints.append(Joint(jname, parent, child, tuple(types), tuple(qs), origin, damping, radius, gear, rotor or 0.0,
                            origin_point, absolute))

    # A tree: every body is the child of exactly one joint, and its parents lead to the world.
    by_child: dict[str, Joint] = {}
    for j in joints:
        if j.child in by_child:
            raise _err(path, f"joint.{j.name}.child", j.child, "is not a tree: the body already has joint "
                       f"'{by_child[j.child].name}'", "each body the child of exactly one joint")
        by_child[j.child] = j
    for bname in bodies:
        if bname not in by_child:
            raise _err(path, f"body.{bname}", bname, "is not a tree: no joint places this body",
                       "each body the child of exactly one joint")
    order: list[str] = []
    for bname in bodies:
        chain, b = [], bname
        while b != "world" and b not in order:
            if b in chain:
                raise _err(path, f"joint.{by_child[b].name}.parent", by_child[b].parent,
                           "is not a tree: the joints form a loop", "parents that lead to 'world'")
            chain.append(b)
            b = by_child[b].parent
        order.extend(reversed(chain))

    actuators = []
    for i, a in enumerate(data.get("actuator", [])):
        pre = f"actuator[{i}]"
        _unknown(path, pre, a, ACTUATOR_ALLOWED)
        aname = _ident(path, f"{pre}.name", _required(path, pre, a, "name"))
        c = _required(path, f"actuator.{aname}", a, "q")
        if c not in coords:
            raise _err(path, f"actuator.{aname}.q", c, "names no coordinate", ", ".join(coords))
        j = next(x for x in joints if c in x.coords)
        actuators.append(Actuator(aname, c, j.gear_ratio or 1.0))

    ref = data.get("reference", {})
    if not isinstance(ref, dict):
        raise _err(path, "reference", ref, "has the wrong type", "a table coordinate = value")
    reference = {}
    for c, v in ref.items():
        if c not in coords:
            raise _err(path, f"reference.{c}", v, "names no coordinate", ", ".join(coords))
        reference[c] = check_value(path, f"reference.{c}", Key("rad or m", "reference pose"), v)

    return Description(path=path, name=name, gravity=gravity,
                       bodies=tuple(bodies[b] for b in order),
                       joints=tuple(by_child[b] for b in order),
                       actuators=tuple(actuators), reference=reference,
                       joints_in_file_order=tuple(joints))


def load(path: str | Path, check_regular: bool = True, ignore: tuple[str, ...] = ()) -> Description:
    """Read and check a description file; with ``check_regular`` also that M(q_ref) is regular.

    ``ignore`` names top-level tables that belong to another reader of the same
    file (e.g. the WIP's [control], [[case]] of params/wip.toml); every other
    table must be one of SECTIONS, so that a misspelt table is still an error.
    """
    path = Path(path)
    d = parse(path, {k: v for k, v in read_toml(path).items() if k not in ignore})
    if check_regular:
        from .planar import mass_matrix_numeric
        import numpy as np
        M = mass_matrix_numeric(d, d.q_reference())
        ev = np.linalg.eigvalsh(0.5 * (M + M.T))
        if not (ev.min() > 1e-12 * max(ev.max(), 1e-300)) or not math.isfinite(ev.max()):
            raise _err(path, "reference", d.reference, f"gives a singular mass matrix "
                       f"(eigenvalues {ev.min():.3g} .. {ev.max():.3g})",
                       "a description whose every coordinate moves some mass or inertia")
    return d
