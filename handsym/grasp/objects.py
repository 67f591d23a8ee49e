"""Objects as data: the attributes of thesis Section 5.5 read from TOML files.

An object file describes the solid as named parts made of primitives (:mod:`.shapes`) or
triangle meshes (:mod:`.meshes`: ``shape = "mesh"``, ``file``, ``unit``, ``scale``), what supports
it (``[support]``: ``kind`` "table" by default, "wall" or "none", ``point``, ``normal``; see
:class:`Support`), its
density (so weight W = V·γ), temperature, fragility, the tasks it affords, its initial and
final position, the decision network that picks a grasp type from the task and attributes
(:mod:`.decision`), and for each grasp type the part to grasp and how. The library shipped
with handsym is in ``handsym/data/objects``; :func:`load_object` takes a library name or a
path. A malformed file raises :class:`ObjectFileError` naming the file, the field and what
was expected; nothing is half-loaded (the object is built only once every field checked).
See ``docs/grasping.md`` for the file format; the data classes are in :mod:`.object_types`.
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path
from types import MappingProxyType

import numpy as np

from handsym.errors import InputError
from handsym.grasp.decision import ACTIVATIONS, ATTRIBUTES, DecisionNetwork, Perceptron
from handsym.grasp.methods import METHODS
from handsym.grasp.methods.wrap import OBLIQUE_EXPECTED, obliquities
from handsym.grasp.object_types import (
    SUPPORT_KINDS,
    GraspObject,
    GraspSpec,
    ObjectFileError,
    Part,
    StabilitySpec,
    Support,
)
from handsym.grasp.rules import Action, ActionKind
from handsym.grasp.shapes import SHAPE_FIELDS, SHAPES, frame_from_axis
from handsym.model import frozen as _frozen

__all__ = ["library_names", "load_library", "load_object", "parse_object", "MESH_FIELDS"]

# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------

def library_names() -> tuple[str, ...]:
    """Names of the objects shipped with handsym."""
    d = resources.files("handsym") / "data" / "objects"
    return tuple(sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml")))


def load_library() -> dict[str, GraspObject]:
    return {n: load_object(n) for n in library_names()}


def load_object(name_or_path) -> GraspObject:
    """An object from the library (``"mug"``) or from a TOML file (a path)."""
    if isinstance(name_or_path, Path) or (isinstance(name_or_path, str)
                                          and (name_or_path.endswith(".toml")
                                               or "/" in name_or_path)):
        path = Path(name_or_path)
        if path.is_dir():
            raise ValueError(f"object file {path} is a folder, not a .toml file")
        if not path.is_file():
            raise ValueError(f"object file {path} does not exist")
        text = path.read_text(encoding="utf-8")
        return parse_object(text, str(path), base_dir=path.parent)
    if not isinstance(name_or_path, str):
        raise ValueError(f"object must be a library name or a path, got {name_or_path!r}")
    names = library_names()
    if name_or_path not in names:
        raise ValueError(f"unknown object {name_or_path!r}; library: {', '.join(names)} "
                         "(or give the path of a .toml file)")
    res = resources.files("handsym") / "data" / "objects" / f"{name_or_path}.toml"
    return parse_object(res.read_text(encoding="utf-8"), f"handsym/data/objects/"
                                                         f"{name_or_path}.toml",
                        base_dir=Path(str(res)).parent)


class _Reader:
    """Typed field access that raises :class:`ObjectFileError` naming the field."""

    def __init__(self, source: str):
        self.source = source

    def err(self, field, expected, got=None):
        return ObjectFileError(self.source, field, expected, got)

    def get(self, table, key, prefix, kind, required=True, default=None):
        field = f"{prefix}{key}"
        if key not in table:
            if required:
                raise self.err(field, f"{kind} (the field is missing)")
            return default
        v = table[key]
        if kind.startswith("string"):
            if not isinstance(v, str) or not v:
                raise self.err(field, "a non-empty string", v)
            return v
        if kind.startswith("positive number"):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v <= 0:
                raise self.err(field, kind, v)
            return float(v)
        if kind.startswith("number"):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise self.err(field, kind, v)
            return float(v)
        if kind.startswith("3-vector"):
            if (not isinstance(v, list) or len(v) != 3
                    or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                               and math.isfinite(x) for x in v)):
                raise self.err(field, kind, v)
            return tuple(float(x) for x in v)
        if kind.startswith("2-vector"):
            if (not isinstance(v, list) or len(v) != 2
                    or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                               for x in v)):
                raise self.err(field, kind, v)
            return tuple(float(x) for x in v)
        if kind.startswith("list of strings"):
            if not isinstance(v, list) or not v or not all(isinstance(x, str) and x for x in v):
                raise self.err(field, kind, v)
            if len(set(v)) != len(v):
                raise self.err(field, kind + " without repeats", v)
            return tuple(v)
        if kind == "table":
            if not isinstance(v, dict):
                raise self.err(field, "a table", v)
            return v
        if kind == "array of tables":
            if not isinstance(v, list) or not v or not all(isinstance(x, dict) for x in v):
                raise self.err(field, "an array of tables ([[...]])", v)
            return v
        raise AssertionError(kind)


_TOP_FIELDS = {"name", "description", "density", "temperature", "fragility", "tasks",
               "initial_position", "final_position", "part", "decision", "grasp", "stability",
               "weight_class", "final_turn", "support"}


def parse_object(text: str, source: str = "<string>", base_dir=None) -> GraspObject:
    """Build a :class:`GraspObject` from TOML text (``source`` names it in errors; mesh
    files are relative to ``base_dir``, default the folder of ``source``)."""
    r = _Reader(source)
    r.base_dir = Path(source).parent if base_dir is None else Path(base_dir)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ObjectFileError(source, "(syntax)", f"valid TOML ({exc})") from None
    unknown = sorted(set(data) - _TOP_FIELDS)
    if unknown:
        raise r.err(unknown[0], f"one of the known fields: {', '.join(sorted(_TOP_FIELDS))}")
    name = r.get(data, "name", "", "string")
    description = r.get(data, "description", "", "string", required=False, default=name)
    density = r.get(data, "density", "", "positive number (g/cm³)")
    temperature = r.get(data, "temperature", "", "string", required=False)
    fragility = r.get(data, "fragility", "", "string", required=False)
    weight_class = r.get(data, "weight_class", "", "string", required=False)
    tasks = r.get(data, "tasks", "", "list of strings (the tasks the object affords)")
    initial = r.get(data, "initial_position", "", "3-vector of mm", required=False,
                    default=(0.0, 0.0, 0.0))
    final = r.get(data, "final_position", "", "3-vector of mm", required=False, default=initial)
    turn = (0.0, 0.0, 1.0, 0.0)
    if "final_turn" in data:
        ft = r.get(data, "final_turn", "", "table")
        if set(ft) - {"axis", "deg"}:
            raise r.err("final_turn", "only the keys axis and deg", sorted(ft))
        axis = r.get(ft, "axis", "final_turn.", "3-vector (the turn's axis, object frame)")
        if math.hypot(*axis) < 1e-9:
            raise r.err("final_turn.axis", "a non-zero 3-vector", list(axis))
        turn = (*axis, r.get(ft, "deg", "final_turn.", "number (degrees)"))

    parts = {}
    for k, t in enumerate(r.get(data, "part", "", "array of tables")):
        part = _parse_part(r, t, f"part[{k}].")
        if part.name in parts:
            raise r.err(f"part[{k}].name", "a part name not used before", part.name)
        parts[part.name] = part

    if "decision" not in data and "grasp" not in data:  # geometry, attributes, tasks only
        decision, grasps = _default_grasps(parts, tasks)
    else:
        dec = r.get(data, "decision", "", "table")
        decision = _parse_decision(r, dec, tasks)
        for attr, value in (("temperature", temperature), ("weight", weight_class)):
            if value is not None and attr in decision.encoding \
                    and value not in decision.encoding[attr]:
                field = "weight_class" if attr == "weight" else attr
                raise r.err(field, f"one of {', '.join(decision.encoding[attr])}", value)

        gtab = r.get(data, "grasp", "", "table")
        grasps = {}
        for g in decision.grasp_types:
            if g not in gtab:
                raise r.err(f"grasp.{g}", f"a [grasp.{g}] table (the decision can choose '{g}')")
        for g, t in gtab.items():
            if not isinstance(t, dict):
                raise r.err(f"grasp.{g}", "a table", t)
            grasps[g] = _parse_grasp(r, g, t, parts)

    stab = None
    if "stability" in data:
        st = r.get(data, "stability", "", "table")
        stab = StabilitySpec(r.get(st, "base_radius", "stability.", "positive number (mm)"),
                             r.get(st, "push_force", "stability.", "positive number (N)"))

    support = _parse_support(r, data.get("support", {}))
    if support is not None and support.kind == "table":
        _check_above_table(r, parts, support)
    return GraspObject(name, description, source, MappingProxyType(parts), density,
                       temperature, fragility, tasks, _frozen(initial), _frozen(final),
                       decision, MappingProxyType(grasps), stab, weight_class, turn,
                       support)


def _parse_support(r: _Reader, t) -> Support | None:
    if not isinstance(t, dict):
        raise r.err("support", "a table ([support])", t)
    extra = sorted(set(t) - {"kind", "point", "normal"})
    if extra:
        raise r.err(f"support.{extra[0]}", "a support field: kind, point, normal")
    kind = r.get(t, "kind", "support.", "string", required=False, default="table")
    if kind not in SUPPORT_KINDS:
        raise r.err("support.kind", f"one of {', '.join(SUPPORT_KINDS)}", kind)
    if kind == "none":
        if set(t) - {"kind"}:
            raise r.err("support", 'no point or normal with kind = "none"')
        return None
    point = r.get(t, "point", "support.", "3-vector of mm", required=False,
                  default=(0.0, 0.0, 0.0))
    normal = np.array(r.get(t, "normal", "support.", "3-vector (direction)",
                            required=(kind == "wall"), default=(0.0, 0.0, 1.0)))
    if np.linalg.norm(normal) < 1e-12:
        raise r.err("support.normal", "a non-zero direction", list(normal))
    return Support(kind, _frozen(point), _frozen(normal / np.linalg.norm(normal)))


#: mm: how far a part may reach through the table it rests on (its mesh's rounding)
TABLE_TOLERANCE = 1.0


def _check_above_table(r: _Reader, parts, support) -> None:
    """An object rests on its table: no part reaches through it (a part placed by a wrong
    ``center``, e.g. the cylinder's centre at its base, planned as if the table were not
    there: the hand above it, the object half inside). A wall is not checked: a lever's
    post may stand in its door."""
    for k, part in enumerate(parts.values()):
        low = float(np.min((part.shape.mesh().vertices - support.point) @ support.normal))
        if low < -TABLE_TOLERANCE:
            pt, n = (f"[{', '.join(f'{x:g}' for x in v)}]" for v in (support.point,
                                                                      support.normal))
            raise r.err(f"part[{k}].center", f"a part on or above its table (the plane "
                        f"through {pt} mm, normal {n}; see [support]): '{part.name}' reaches "
                        f"{-low:.1f} mm through it; move its center that much along the "
                        "normal")


def _parse_part(r: _Reader, t: dict, prefix: str) -> Part:
    name = r.get(t, "name", prefix, "string")
    shape = r.get(t, "shape", prefix, "string")
    if shape not in SHAPES and shape != "mesh":
        raise r.err(f"{prefix}shape", f"one of {', '.join(SHAPES)}, mesh", shape)
    fields = MESH_FIELDS if shape == "mesh" else SHAPE_FIELDS[shape]
    allowed = set(fields) | {"name", "shape", "center", "axis", "x_axis", "rho"}
    if shape == "torus":
        allowed.add("arc_deg")
    extra = sorted(set(t) - allowed)
    if extra:
        raise r.err(f"{prefix}{extra[0]}", f"a field of a {shape}: {', '.join(sorted(allowed))}")
    center = np.array(r.get(t, "center", prefix, "3-vector of mm", required=False,
                            default=(0.0, 0.0, 0.0)))
    axis = r.get(t, "axis", prefix, "3-vector (direction)", required=False,
                 default=(0.0, 0.0, 1.0))
    x_axis = r.get(t, "x_axis", prefix, "3-vector (direction)", required=False)
    if np.linalg.norm(axis) < 1e-12:
        raise r.err(f"{prefix}axis", "a non-zero direction", list(axis))
    if x_axis is not None and np.linalg.norm(np.cross(axis, x_axis)) < 1e-9:
        raise r.err(f"{prefix}x_axis", "a direction not parallel to the axis", list(x_axis))
    rot = frame_from_axis(axis, x_axis)
    if shape == "mesh":
        prim = _parse_mesh(r, t, prefix, _frozen(center), _frozen(rot))
        rho = r.get(t, "rho", prefix, "positive number (mm)", required=False,
                    default=prim.size / 2)
        return Part(name, prim, rho)
    kw = {}
    for f in SHAPE_FIELDS[shape]:
        if f == "extent":
            e = r.get(t, f, prefix, "3-vector of positive mm")
            if min(e) <= 0:
                raise r.err(f"{prefix}{f}", "3-vector of positive mm", list(e))
            kw[f] = e
        else:
            kw[f] = r.get(t, f, prefix, "positive number (mm)")
    if shape == "torus":
        if kw["minor_radius"] >= kw["major_radius"]:
            raise r.err(f"{prefix}minor_radius", "less than major_radius",
                        kw["minor_radius"])
        arc = r.get(t, "arc_deg", prefix, "positive number (degrees, at most 360)",
                    required=False, default=360.0)
        if arc > 360.0:
            raise r.err(f"{prefix}arc_deg", "positive number (degrees, at most 360)", arc)
        kw["arc"] = math.radians(arc)
    prim = SHAPES[shape](center=_frozen(center), rotation=_frozen(rot), **kw)
    default_rho = kw.get("radius", kw.get("major_radius", prim.size / 2))
    rho = r.get(t, "rho", prefix, "positive number (mm)", required=False, default=default_rho)
    return Part(name, prim, rho)


def _nearest_primitive(shape) -> tuple[str, float]:
    """(kind, thickness mm) by which a part's grasp is chosen: a primitive's own kind and its
    smallest dimension across (a box's extent, a cylinder's diameter); a mesh as the primitive
    its oriented bounding box is nearest (so that a mesh glass gets the primitive glass's
    grasp): its extents within 20 % and filling under 0.65 of the box (a ball 0.52, a
    cylinder 0.79) "round", spread at the fingertips (the sphere precision grasp needs a
    sphere's radius, and on a mesh its search took 163 s of CPU for a 30 mm ball); a round
    cross-section (the two smaller extents within 20 %) a cylinder; else a box."""
    if shape.kind == "box":
        return "box", float(min(shape.extent))
    if shape.kind == "cylinder":
        return "cylinder", 2.0 * shape.radius
    if shape.kind != "mesh":
        return shape.kind, np.inf
    e = np.sort(shape.surface.bounding_box_oriented.primitive.extents)
    if e[0] > 30.0 and e[0] >= 0.8 * e[2] and shape.volume / float(np.prod(e)) < 0.65:
        return "round", float(e[0])
    return ("cylinder" if e[0] > 30.0 and e[0] >= 0.8 * e[1] else "box"), float(e[0])


def _default_grasps(parts, tasks):
    """For a file with no [decision] and no [grasp]: one grasp type, "auto", on the largest
    part, its action and method from the part's shape and size (Section 5.7's rules: a part
    the hand can close round is grasped with power, a thin one (under 30 mm: a box's
    thickness, a cylinder's diameter) pinched, a handle hooked, a
    sphere held at its fingertips); the site is the planner's to find."""
    part = max(parts.values(), key=lambda p: p.shape.volume)
    kind, thickness = _nearest_primitive(part.shape)
    if kind == "torus":
        action, method = "PH", "hook"
    elif kind == "sphere":
        action, method = "PH", "sphere_precision"
    elif kind in ("cylinder", "box") and thickness <= 30.0:
        # thinner than 30 mm: pinched (a pen lying on the table from above, methods.pinch)
        action, method = "PI", "pinch"
    elif kind in ("cylinder", "box") and part.rho <= 45.0:
        action, method = "PG", "wrap"
    else:
        action, method = "PH", "spread"
    # a cylinder lies obliquely across the palm, the thumb round its far side (Napier's power
    # grip, as the bottle's and the mug's files say): square to the palm the model's thumb
    # meets only the near side (a 70 mm glass held 2 of 7 runs square, 7 of 7 oblique)
    opts = {"oblique_deg": 30.0} if method == "wrap" and kind == "cylinder" else {}
    spec = GraspSpec("auto", part.name, action, method, None, None, None, None, None,
                     MappingProxyType(opts))
    return DecisionNetwork({}, (), "auto"), {"auto": spec}


#: The fields of a mesh part besides center/axis/x_axis (see :mod:`.meshes`).
MESH_FIELDS = ("file", "unit", "scale")


def _parse_mesh(r: _Reader, t: dict, prefix: str, center, rot):
    from handsym.grasp.meshes import UNITS, MeshError, MeshSolid, load_mesh

    file = r.get(t, "file", prefix, "string (an STL, OBJ or PLY file, relative to the "
                                    "object file)")
    unit = r.get(t, "unit", prefix, 'string: the unit of the file\'s numbers, "mm" or "m"')
    if unit not in UNITS:
        raise r.err(f"{prefix}unit", '"mm" or "m" (the unit of the mesh file\'s numbers)', unit)
    scale = r.get(t, "scale", prefix, "positive number", required=False, default=1.0)
    path = r.base_dir / file
    try:
        mesh = load_mesh(path, unit, scale)
    except MeshError as exc:
        raise r.err(prefix + exc.field, exc.expected) from None
    return MeshSolid(center=center, rotation=rot, surface=mesh, file=str(path))


def _parse_decision(r: _Reader, dec: dict, tasks) -> DecisionNetwork:
    # no encoding: no attribute feeds the perceptrons (a file with one grasp, its default)
    enc_t = r.get(dec, "encoding", "decision.", "table", required=False, default={})
    encoding = {}
    for attr, table in enc_t.items():
        field = f"decision.encoding.{attr}"
        if attr not in ATTRIBUTES:
            raise r.err(field, f"an attribute name: {', '.join(ATTRIBUTES)}")
        if not isinstance(table, dict) or not table:
            raise r.err(field, "a table of value = +1 / -1", table)
        for v, code in table.items():
            if isinstance(code, bool) or code not in (1, -1):
                raise r.err(f"{field}.{v}", "+1 or -1 (the thesis's input coding)", code)
        encoding[attr] = {v: float(c) for v, c in table.items()}
    if "task" in encoding:
        missing = [t for t in tasks if t not in encoding["task"]]
        if missing:
            raise r.err("decision.encoding.task", f"a code for every task (missing: "
                        f"{', '.join(missing)})")
    default = r.get(dec, "default", "decision.", "string (the grasp type when no "
                                                 "perceptron fires)")
    perceptrons = []
    for k, t in enumerate(dec.get("perceptron", [])):
        prefix = f"decision.perceptron[{k}]."
        if not isinstance(t, dict):
            raise r.err(f"decision.perceptron[{k}]", "a table", t)
        g = r.get(t, "grasp", prefix, "string")
        w = t.get("weights")
        if (not isinstance(w, list) or len(w) != len(ATTRIBUTES)
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                           and math.isfinite(x) for x in w)):
            raise r.err(f"{prefix}weights", f"a list of {len(ATTRIBUTES)} numbers, one per "
                        f"attribute ({', '.join(ATTRIBUTES)})", w)
        used = [ATTRIBUTES[i] for i, x in enumerate(w) if x != 0 and ATTRIBUTES[i] not in
                encoding]
        if used:
            raise r.err(f"{prefix}weights", f"zero weight for attributes without an encoding "
                        f"({', '.join(used)})", w)
        b = r.get(t, "bias", prefix, "number", required=False, default=0.0)
        act = r.get(t, "activation", prefix, "string", required=False, default="hardlim")
        if act not in ACTIVATIONS:
            raise r.err(f"{prefix}activation", f"one of {', '.join(ACTIVATIONS)}", act)
        perceptrons.append(Perceptron(g, tuple(float(x) for x in w), b, act))
    types = [p.grasp for p in perceptrons] + [default]
    if len(set(types)) != len(types):
        raise r.err("decision", "each grasp type decided by one perceptron or the default",
                    types)
    return DecisionNetwork(encoding, tuple(perceptrons), default)


_GRASP_FIELDS = {"part", "action", "method", "at", "fingers_along", "fingers", "heavy_action",
                 "heavy_method",
                 "alpha_deg", "beta_deg", "standoff", "palm_distance", "depth", "inset",
                 "oblique_deg", "thumb_across_deg"}


def _parse_grasp(r: _Reader, g: str, t: dict, parts) -> GraspSpec:
    prefix = f"grasp.{g}."
    extra = sorted(set(t) - _GRASP_FIELDS)
    if extra:
        raise r.err(prefix + extra[0], f"a grasp field: {', '.join(sorted(_GRASP_FIELDS))}")
    part = r.get(t, "part", prefix, "string")
    if part not in parts:
        raise r.err(prefix + "part", f"the name of a part: {', '.join(parts)}", part)
    actions = {}
    for key in ("action", "heavy_action"):
        a = r.get(t, key, prefix, "string", required=(key == "action"))
        if a is not None:
            try:
                if len(a) == 2:
                    ActionKind(a)
                else:
                    Action.parse(a)
            except ValueError as exc:
                raise r.err(prefix + key, f"an elementary action (PL, PS, PI, PG, PH, TO, "
                            f"optionally numbered): {exc}", a) from None
        actions[key] = a
    method = r.get(t, "method", prefix, "string")
    if method not in METHODS:
        raise r.err(prefix + "method", f"one of {', '.join(METHODS)}", method)
    heavy_method = r.get(t, "heavy_method", prefix, "string", required=False)
    if heavy_method is not None and heavy_method not in METHODS:
        raise r.err(prefix + "heavy_method", f"one of {', '.join(METHODS)}", heavy_method)
    # the site: optional overrides, the planner searches when they are absent
    at = r.get(t, "at", prefix, "2-vector (u, v) on the part", required=False)
    along = r.get(t, "fingers_along", prefix, "3-vector (direction)", required=False)
    if along is not None and np.linalg.norm(along) < 1e-12:
        raise r.err(prefix + "fingers_along", "a non-zero direction", list(along))
    fingers = r.get(t, "fingers", prefix, "list of strings", required=False)
    if fingers is not None:
        from handsym.model import FINGER_NAMES

        bad = [f for f in fingers if f not in FINGER_NAMES]
        if bad:
            raise r.err(prefix + "fingers", f"finger names ({', '.join(FINGER_NAMES)})", bad)
    opts = {}
    for k in ("alpha_deg", "beta_deg", "standoff", "palm_distance", "depth", "inset",
              "thumb_across_deg"):
        if k in t:
            opts[k] = r.get(t, k, prefix, "number")
    if "oblique_deg" in t:  # one angle, or several for the physics gate to try in turn
        try:
            angles = obliquities(t["oblique_deg"])
        except InputError:
            raise r.err(prefix + "oblique_deg", OBLIQUE_EXPECTED, t["oblique_deg"]) from None
        opts["oblique_deg"] = angles if isinstance(t["oblique_deg"], list) else angles[0]
    return GraspSpec(g, part, actions["action"], method, at, along, fingers,
                     actions["heavy_action"], heavy_method, MappingProxyType(opts))
