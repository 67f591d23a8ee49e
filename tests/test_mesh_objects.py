"""Mesh objects (handsym.grasp.meshes): loading, checks that say what to fix, mass properties,
supports, and distances to them through coal (their convex decomposition)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from handsym import collision
from handsym.grasp.object_types import ObjectFileError
from handsym.grasp.objects import load_object, parse_object
from handsym.grasp.shapes import Sphere

MESH_OBJECT = """
name = "thing"
density = 1.0
tasks = ["move"]
[[part]]
name = "body"
shape = "mesh"
file = "{file}"
unit = "{unit}"
{extra}
[decision]
default = "move"
[decision.encoding]
task = {{ move = 1 }}
[grasp.move]
part = "body"
action = "PG"
method = "wrap"
fingers_along = [0.0, 1.0, 0.0]
"""


def mesh_file(tmp_path, mesh, name="thing.stl", unit="mm", extra=""):
    mesh.export(tmp_path / name)
    return MESH_OBJECT.format(file=name, unit=unit, extra=extra)


def test_mesh_mug_volume_and_inertia_are_the_mugs():
    mug, primitive = load_object("mug_mesh"), load_object("mug")
    side, handle = primitive.parts["side"].shape, primitive.parts["handle"].shape
    # independent: the primitive mug's wall cylinder less the cavity (4 mm wall, 6 mm
    # bottom), plus the half torus of its handle outside the wall (Pappus)
    cavity = math.pi * (side.radius - 4.0) ** 2 * (side.height - 6.0)
    half_torus = math.pi * handle.major_radius * math.pi * handle.minor_radius ** 2
    assert mug.volume == pytest.approx(side.volume - cavity + half_torus, rel=5e-3)
    assert 250 < mug.mass < 350  # g: a stoneware mug
    inertia = mug.inertia  # g mm², about the centre of mass
    assert inertia[0, 1] == pytest.approx(0, abs=1e-6 * inertia[2, 2])  # symmetric in y = 0
    assert inertia[1, 2] == pytest.approx(0, abs=1e-6 * inertia[2, 2])
    # about the axis: the thick-walled tube's m (R² + r²)/2 (its bottom adds m_b R²/2) plus
    # the handle's share; the tube alone gives a lower bound, the tube with the handle's
    # mass at its outermost radius an upper bound
    rho = mug.density * 1e-3  # g/mm³
    R, r = side.radius, side.radius - 4.0
    wall = rho * math.pi * (R ** 2 - r ** 2) * (side.height - 6.0)
    bottom = rho * math.pi * R ** 2 * 6.0
    tube = wall * (R ** 2 + r ** 2) / 2 + bottom * R ** 2 / 2
    m_handle = rho * half_torus
    lever = R + handle.major_radius + handle.minor_radius
    assert tube < inertia[2, 2] < tube + m_handle * lever ** 2
    assert np.all(np.linalg.eigvalsh(inertia) > 0)


def test_mesh_objects_name_their_support():
    assert load_object("mug_mesh").support.kind == "table"
    door = load_object("door_handle").support
    assert door.kind == "wall" and np.allclose(door.normal, [0.0, -1.0, 0.0])
    assert load_object("key").support is None
    assert load_object("ball").support.kind == "table"  # the default
    np.testing.assert_allclose(load_object("ball").support.normal, [0.0, 0.0, 1.0])


def test_bad_support_is_named(tmp_path):
    text = mesh_file(tmp_path, trimesh.creation.box(extents=(40, 40, 40)))
    with pytest.raises(ObjectFileError, match="support.kind"):
        parse_object(text + '[support]\nkind = "floor"\n', str(tmp_path / "t.toml"))
    with pytest.raises(ObjectFileError, match="support.normal"):
        parse_object(text + '[support]\nkind = "wall"\n', str(tmp_path / "t.toml"))


def test_a_good_mesh_file_loads_in_either_unit(tmp_path):
    box = trimesh.creation.box(extents=(40.0, 30.0, 20.0))
    box.apply_translation((0.0, 0.0, 10.0))  # on its table (z = 0), not through it
    obj = parse_object(mesh_file(tmp_path, box), str(tmp_path / "t.toml"))
    assert obj.volume == pytest.approx(24000.0, rel=1e-9)
    metres = box.copy().apply_scale(1e-3)
    obj_m = parse_object(mesh_file(tmp_path, metres, "m.obj", "m", "scale = 2.0"),
                         str(tmp_path / "t.toml"))
    assert obj_m.volume == pytest.approx(8 * 24000.0, rel=1e-6)
    # a convex mesh is one convex piece for coal: distances are exact
    ball = collision.primitive_collider("p", Sphere(np.array([0.0, 0.0, 30.0]), np.eye(3),
                                                    radius=5.0))
    d = ball.distances(collision.object_collider(obj))[0]
    assert d.distance == pytest.approx(30.0 - 20.0 - 5.0, abs=1e-6)


@pytest.mark.parametrize("case, says", [
    ("open", "watertight"),
    ("inside out", "encloses a volume"),
    ("tiny", "is its unit 'm'"),
    ("huge", "is its unit 'mm'"),
    ("missing", "does not exist"),
    ("format", "ending in .stl, .obj, .ply"),
    ("unit", '"mm" or "m"'),
    ("folder", "is a folder"),
    ("flat", "volume 0 mm³ (it is flat)"),
    ("doubled", "1 edge shared by more than two faces"),
])
def test_each_bad_mesh_says_what_to_fix(tmp_path, case, says):
    box = trimesh.creation.box(extents=(40.0, 30.0, 20.0))
    name, unit = "thing.stl", "mm"
    if case == "open":
        box = trimesh.Trimesh(box.vertices, box.faces[:-2], process=False)
    elif case == "inside out":
        box = trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False)
    elif case == "tiny":
        box.apply_scale(0.04)  # 1.6 mm read as mm: a file in metres written as mm?
    elif case == "huge":
        unit = "m"  # 40 m
    elif case == "format":
        name = "thing.3mf"
    elif case == "unit":
        unit = "inch"
    elif case == "flat":  # closed, every edge in two faces, but its four corners coplanar
        box = trimesh.Trimesh([[0, 0, 0], [50, 0, 0], [0, 50, 0], [20, 20, 0]],
                              [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]], process=False)
    elif case == "doubled":  # a square's two faces each way: no open edge, not a manifold
        box = trimesh.Trimesh([[0, 0, 0], [50, 0, 0], [50, 50, 0], [0, 50, 0]],
                              [[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]], process=False)
    text = mesh_file(tmp_path, box, name if case != "format" else "thing.stl", unit)
    if case == "folder":
        (tmp_path / "thing.stl").unlink()
        (tmp_path / "thing.stl").mkdir()
    if case == "format":
        text = text.replace("thing.stl", name)
    if case == "missing":
        text = text.replace("thing.stl", "nothere.stl")
    with pytest.raises(ObjectFileError, match="part\\[0\\]") as info:
        parse_object(text, str(tmp_path / "t.toml"))
    assert says in str(info.value) and "t.toml" in str(info.value)


def test_distances_to_the_mesh_mug_see_its_cavity_and_wall():
    mug = collision.object_collider(load_object("mug_mesh"))

    def probe(p, r=3.0):
        ball = collision.primitive_collider("probe", Sphere(np.asarray(p, float), np.eye(3),
                                                            radius=r))
        return ball.distances(mug)[0].distance

    # in the cavity's middle, 50 mm up: 36 mm from the inner wall (a 96-gon), 44 above the
    # bottom
    assert probe([0.0, 0.0, 50.0]) == pytest.approx(36.0 - 3.0, abs=0.05)
    # pressed 2 mm into the outer wall on the side opposite the handle
    assert probe([-(40.0 + 3.0 - 2.0), 0.0, 50.0]) == pytest.approx(-2.0, abs=0.5)
    # through the handle's hole: clear of the bar and the wall
    assert probe([40.0 + 14.0, 0.0, 50.0], r=4.0) > 2.0


def test_distances_to_a_mesh_agree_with_trimeshs_exact_signed_distance():
    """Balls of 5 mm at 80 points of the mug's surface, clear of it, touching it and pressed
    1.5 mm in (in its concave corners a touching ball may truly penetrate): coal's BVH with
    the mesh's signed distance agrees with trimesh's exact (slow) signed distance."""
    obj = load_object("mug_mesh")
    mesh = obj.parts["mug"].shape.surface
    col = collision.object_collider(obj)
    pts, faces = trimesh.sample.sample_surface(mesh, 80, seed=2)
    for offset in (3.0, 0.0, -1.5):
        centres = pts + mesh.face_normals[faces] * (5.0 + offset)
        exact = -trimesh.proximity.signed_distance(mesh, centres) - 5.0
        got = [collision.primitive_collider("b", Sphere(c, np.eye(3), radius=5.0))
               .distances(col)[0].distance for c in centres]
        np.testing.assert_allclose(got, exact, atol=0.1)


def _tetrahedron():
    from handsym.grasp.meshes import MeshSolid

    v = 30.0 * np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    tet = trimesh.Trimesh(v, [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    tet.fix_normals()
    return MeshSolid(center=np.array([5.0, -3.0, 2.0]), rotation=np.eye(3), surface=tet,
                     file="")


@pytest.mark.parametrize("name", ["mug_mesh", "screwdriver", "tetrahedron"])
def test_a_meshs_signed_distance_is_trimeshs_exact_one(name):
    """MeshSolid.signed_distance (libigl's closest point, signed by the pseudonormal there)
    against trimesh's exact signed distance (closest point, sign by ray test; slow) at 1500
    random points of each shipped mesh: 500 within 5 mm of its surface, 500 near its
    vertices and edges (where the pseudonormal is an edge's or a vertex's, not a face's) and
    500 anywhere up to 40 mm beyond its bounds; to 1e-6 mm, and the sign of every point that
    is not on the surface. The tetrahedron's edges turn its normal by 109°: there a face's
    normal alone gives the wrong sign (47 of its 500 points near edges and vertices)."""
    solid = _tetrahedron() if name == "tetrahedron" else \
        next(iter(load_object(name).parts.values())).shape
    mesh = solid.surface
    rng = np.random.default_rng(7)
    pts, faces = trimesh.sample.sample_surface(mesh, 500, seed=7)
    near = pts + mesh.face_normals[faces] * rng.uniform(-5.0, 5.0, (500, 1))
    v, e = mesh.vertices, mesh.edges_unique
    features = np.concatenate([v, (v[e[:, 0]] + v[e[:, 1]]) / 2])
    spread = 3.0 if name == "tetrahedron" else 1.0  # mm
    sharp = features[rng.choice(len(features), 500)] + rng.normal(0.0, spread, (500, 3))
    far = rng.uniform(mesh.bounds[0] - 40.0, mesh.bounds[1] + 40.0, (500, 3))
    local = np.concatenate([near, sharp, far])
    exact = -trimesh.proximity.signed_distance(mesh, local)  # trimesh: positive inside
    got = solid.signed_distance(solid.center + local @ solid.rotation.T)  # the object frame
    np.testing.assert_allclose(got, exact, atol=1e-6)
    off = np.abs(exact) > 1e-6
    assert np.array_equal(got[off] < 0, exact[off] < 0)
    # a bound clips, it does not change what is inside it
    np.testing.assert_array_equal(solid._local_sdf(local, bound=10.0),
                                  np.clip(solid._local_sdf(local), -10.0, 10.0))


def test_contact_normals_on_a_mesh_are_its_faces_and_the_distances_gradient():
    """assess.inward_normals on a mesh takes the normal of the face nearest each point (one
    query): at 80 surface points it equals the signed distance's central differences (the
    path every other object takes) but at kinks, and is minus trimesh's face normal there (or a
    neighbouring face's); 10 mm off the surface the differences are used."""
    from handsym.grasp.assess import inward_normals

    obj = load_object("mug_mesh")
    mesh = obj.parts["mug"].shape.surface
    pts, faces = trimesh.sample.sample_surface(mesh, 80, seed=3)
    got = inward_normals(obj, pts)
    # the sampled face's, or where the nearest sample lies across an edge, its neighbour's:
    # one step of the mug's 96-gon (3.75°) or of its handle's 24-gon (15°)
    ang = np.degrees(np.arccos(np.clip(np.sum(got * -mesh.face_normals[faces], axis=1), -1, 1)))
    assert ang.max() <= 15.0 + 1e-3 and (ang < 1e-3).mean() >= 0.9, np.sort(ang)[-5:]

    class OnlyDistance:  # no parts: the differences of the signed distance
        signed_distance = staticmethod(obj.signed_distance)

    # the differences agree but where the nearest sample changes within their 1e-4 mm step
    # (a kink of the distance: there they blend two faces' normals, not a face's)
    same = np.abs(got - inward_normals(OnlyDistance(), pts)).max(axis=1) < 1e-6
    assert same.mean() >= 0.95, same.mean()
    off = pts[:5] + 10.0 * mesh.face_normals[faces[:5]]
    np.testing.assert_allclose(inward_normals(obj, off), inward_normals(OnlyDistance(), off),
                               atol=1e-6)


def test_inset_is_accepted_and_sizes_have_no_silent_defaults(tmp_path):
    """Issue 11 point 5: the documented hook option `inset` is read; a primitive without its
    size is an error (no silent 1.0 mm), in Python and in an object file."""
    mug = (load_object.__globals__["resources"].files("handsym") / "data" / "objects"
           / "mug.toml").read_text(encoding="utf-8")
    text = mug.replace('method = "hook"', 'method = "hook"\ninset = 0.4')
    assert parse_object(text, "mug.toml").grasps["handle"].options["inset"] == 0.4
    with pytest.raises(TypeError):
        Sphere(np.zeros(3), np.eye(3))  # no radius
    with pytest.raises(ObjectFileError, match="part\\[0\\].radius"):
        parse_object(mug.replace("radius = 40.0\n", "", 1), "mug.toml")


def test_the_palm_pressed_into_a_mesh_reports_its_depth():
    """A mesh slab under the flat hand whose top is 3 mm above the palm's palmar face: the
    palm's depth into it is 3 mm (the palm is not a capsule: its vertices and their midpoints
    are what is measured)."""
    from handsym import Hand
    from handsym.grasp.meshes import MeshSolid

    hand = Hand()
    q = np.zeros(25)
    palm_bottom = hand.body(q).palm_vertices[:, 2].min()
    slab = trimesh.creation.box(extents=(300.0, 300.0, 20.0))
    solid = MeshSolid(center=np.array([0.0, 50.0, palm_bottom + 3.0 - 10.0]), rotation=np.eye(3),
                      surface=slab, file="")
    d = collision.hand_collider(hand, q, frame="wrist").distances(
        collision.primitive_collider("slab", solid), [("palm", "slab")])[0]
    assert d.distance == pytest.approx(-3.0, abs=0.05)
    np.testing.assert_allclose(d.normal, [0.0, 0.0, -1.0], atol=1e-6)  # move the slab down


def test_a_ring_mesh_has_no_normal_through_its_hole_and_its_sites_skip_it(tmp_path):
    """A torus mesh's X(u, v) (where rays from its centre of mass leave it) has no normal
    where the rays pass through its hole: ``regular_normals`` says where, ``normal`` raises
    SingularParametrization there, and the planner's sites and the thumb's targets skip those
    points (the planner raised it as bad input, exit 2, for a user's ring)."""
    from handsym.grasp.shapes import SingularParametrization
    from handsym.grasp.sites import candidate_specs

    ring = trimesh.creation.torus(major_radius=40.0, minor_radius=12.0)
    obj = parse_object(mesh_file(tmp_path, ring, extra="center = [0.0, 0.0, 55.0]"),
                       str(tmp_path / "t.toml"))
    part = obj.parts["body"]
    n, regular = part.shape.regular_normals(np.array([0.0, 0.0]), np.array([0.01, math.pi / 2]))
    assert regular.tolist() == [False, True]  # along the axis, through the hole; the side
    assert np.isnan(n[0]).all() and np.linalg.norm(n[1]) == pytest.approx(1.0)
    assert n[1] @ [1.0, 0.0, 0.0] > 0.99  # the outer equator faces out (u = 0: +x)
    with pytest.raises(SingularParametrization):
        part.shape.normal(0.0, 0.01)
    sites = candidate_specs(obj.grasps["move"], part, (np.zeros(3), np.array([0.0, 0, 1])))
    assert sites and all(np.isfinite(s.fingers_along).all() for s in sites)
    assert all(part.shape.regular_normals(*s.at)[1] for s in sites)


GEOMETRY_ONLY = """
name = "{name}"
density = 0.4
tasks = ["move"]
[[part]]
name = "body"
{part}
"""


@pytest.mark.parametrize("mesh, primitive, z", [
    (trimesh.creation.cylinder(radius=35.0, height=120.0, sections=64),
     'shape = "cylinder"\nradius = 35.0\nheight = 120.0', 60.0),
    (trimesh.creation.box(extents=(60.0, 80.0, 100.0)),
     'shape = "box"\nextent = [60.0, 80.0, 100.0]', 50.0),
    (trimesh.creation.box(extents=(20.0, 80.0, 100.0)),
     'shape = "box"\nextent = [20.0, 80.0, 100.0]', 50.0),
], ids=["glass", "box", "thin box"])
def test_a_geometry_only_mesh_gets_the_primitives_grasp(tmp_path, mesh, primitive, z):
    """A file with geometry and tasks only: the mesh is grasped as the primitive it is (a mesh
    glass wrapped obliquely as the cylinder glass is, not spread at the fingertips; a round
    mesh is still spread: objects._default_grasps)."""
    mesh.export(tmp_path / "m.stl")
    at = f"\ncenter = [0.0, 0.0, {z}]"
    m = parse_object(GEOMETRY_ONLY.format(
        name="m", part='shape = "mesh"\nfile = "m.stl"\nunit = "mm"' + at),
        str(tmp_path / "m.toml")).grasps["auto"]
    p = parse_object(GEOMETRY_ONLY.format(name="p", part=primitive + at),
                     str(tmp_path / "p.toml")).grasps["auto"]
    assert (m.action, m.method, dict(m.options)) == (p.action, p.method, dict(p.options))
