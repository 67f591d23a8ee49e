"""Shaded 3-D renders of a grasp: the hand's body and the object, contacts marked.

Each view is a matplotlib ``mplot3d`` axis showing the triangle meshes of the hand's body
(:mod:`handsym.body`: capsules coloured per finger, the palm) and of the object's parts
(:meth:`Primitive.mesh`), shaded by a light from the viewer, in the world frame (mm). All the
faces of one view are one ``Poly3DCollection``, so matplotlib sorts them by depth together
(the hand in front of the object where it is). Contacts are marked on top: x the target on
the object's surface, o the point of the body that reached it. The support (a table under
the object, the door of a lever handle) is a translucent square. A legend names each
finger's colour.

Views: ``"contacts"`` looks at the contacts from the side they face (from the object's centre
of mass through their centroid, raised 20 deg), ``"front"`` along +y, ``"side"`` along -x,
``"top"`` down -z, ``"oblique"`` from the front-left above.
"""

from __future__ import annotations

import numpy as np

from handsym.figures import finish, pyplot
from handsym.hand import Hand
from handsym.model import FINGER_NAMES
from handsym.plotting import FINGER_COLOURS

__all__ = ["VIEWS", "PALM_COLOUR", "OBJECT_COLOUR", "draw_scene", "legend_handles", "plot_plan",
           "plot_body"]

#: view name -> (elevation, azimuth) of matplotlib's camera, deg (None: chosen per plan)
VIEWS = {
    "contacts": None,
    "front": (0.0, -90.0),
    "side": (0.0, 0.0),
    "top": (90.0, -90.0),
    "oblique": (25.0, -60.0),
}
PALM_COLOUR = "wheat"
OBJECT_COLOUR = "0.72"


def _direction(elev: float, azim: float) -> np.ndarray:
    """Unit vector from the scene toward matplotlib's camera at (elev, azim) deg."""
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _faces(mesh, colour, light: np.ndarray, alpha: float = 1.0):
    """The triangles (n, 3, 3) of ``mesh`` and their shaded RGBA colours (n, 4).

    Large faces (the palm's, a box's) are cut to edges of at most 12 mm first: matplotlib
    sorts faces by their mean depth, which a long face gets wrong against small ones."""
    import trimesh
    from matplotlib.colors import to_rgba

    if len(mesh.faces) and mesh.edges_unique_length.max() > 12.0:
        v, f = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=12.0,
                                                max_iter=6)
        mesh = trimesh.Trimesh(v, f, process=False)
    tri = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    lit = 0.35 + 0.65 * np.abs(np.asarray(mesh.face_normals) @ light)  # two-sided
    rgba = np.tile(to_rgba(colour, alpha), (len(tri), 1))
    rgba[:, :3] *= lit[:, None]
    return tri, rgba


def _object_meshes(obj, offset):
    out = []
    for part in obj.parts.values():
        m = part.shape.mesh()
        m.apply_translation(offset)
        out.append(m)
    return out


def _body_meshes(hand: Hand, q):
    return hand.body(q, frame="world").meshes(sections=12)


def _support_square(obj, offset, size: float):
    """Corners (4, 3) of a square of the support's plane around the object, or None."""
    s = getattr(obj, "support", None)
    if s is None:
        return None
    n = np.asarray(s.normal, dtype=float)
    u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    c = np.asarray(s.point, dtype=float) + offset
    return np.array([c + size * (a * u + b * v) for a, b in ((-1, -1), (1, -1), (1, 1),
                                                              (-1, 1))])


def _equal_box(ax, lo, hi) -> None:
    """Equal scales on a 3-D axis: a cube around the box ``lo``..``hi`` (mm), 5 % margin."""
    centre, half = (lo + hi) / 2, float(np.max(hi - lo)) / 2 * 1.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))


def draw_scene(ax, obj, hands, view: str = "oblique", offset=None, contacts=()):
    """Draw ``obj`` and ``hands`` (pairs of a :class:`~handsym.Hand` placed in the world and
    its posture ``q``) on a 3-D axis from ``view``; ``contacts`` as (target, achieved) pairs."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    off = obj.initial_position if offset is None else np.asarray(offset, dtype=float)
    camera = VIEWS.get(view, VIEWS["oblique"]) if view in VIEWS else None
    if view not in VIEWS:
        raise ValueError(f"unknown view {view!r}; valid: {', '.join(VIEWS)}")
    objects = _object_meshes(obj, off)
    bodies = [_body_meshes(h, q) for h, q in hands]
    if camera is None:  # "contacts": look at them from the side they face
        com = obj.center_of_mass + off
        pts = np.array([a for _, a in contacts]) if contacts else None
        d = (pts.mean(0) - com) if pts is not None else np.array([0.0, -1.0, 0.0])
        d[2] = 0.0
        azim = float(np.degrees(np.arctan2(d[1], d[0]))) if np.linalg.norm(d) > 1e-9 else -90.0
        camera = (20.0, azim)
    light = _direction(*camera)
    tris, cols = [], []
    for m in objects:
        t, c = _faces(m, OBJECT_COLOUR, light)
        tris.append(t)
        cols.append(c)
    for meshes in bodies:
        for name, m in meshes.items():
            colour = PALM_COLOUR if name == "palm" else FINGER_COLOURS[name.split("_")[0]]
            t, c = _faces(m, colour, light)
            tris.append(t)
            cols.append(c)
    tris, cols = np.concatenate(tris), np.concatenate(cols)
    ax.computed_zorder = False
    # edges in the faces' colours close the hairline gaps antialiasing leaves between them
    ax.add_collection3d(Poly3DCollection(tris, facecolors=cols, edgecolors=cols,
                                         linewidths=0.3, zorder=1))
    lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
    square = _support_square(obj, off, 0.45 * float(np.max(hi - lo)))
    if square is not None:
        # kept inside the axes' cube (mplot3d clips nothing: it spilled past the top view)
        centre, half = (lo + hi) / 2, float(np.max(hi - lo)) / 2 * 1.05
        square = np.clip(square, centre - half, centre + half)
        ax.add_collection3d(Poly3DCollection([square], facecolors=[(0.55, 0.45, 0.35, 0.18)],
                                             edgecolors=[(0.4, 0.3, 0.2, 0.5)], zorder=0))
    for target, achieved in contacts:
        ax.scatter(*target, marker="x", color="k", s=40, linewidths=1.5, depthshade=False,
                   zorder=10)
        ax.scatter(*achieved, marker="o", facecolors="none", edgecolors="k", s=36,
                   depthshade=False, zorder=10)
    _equal_box(ax, lo, hi)
    _camera(ax, view, camera)
    return ax


#: the axis a view looks along (not labelled in it)
_ALONG = {"front": "y", "side": "x", "top": "z"}


def _camera(ax, view, camera):
    ax.view_init(elev=camera[0], azim=camera[1])
    if view in _ALONG:
        ax.set_proj_type("ortho")
    else:  # a perspective's box shrunk a little: its tick labels stay inside the panel (at
        # full size the horizontal axis's label lay on the title of the panel below)
        ax.set_box_aspect((1, 1, 1), zoom=0.86)
    for name in "xyz":
        axis = getattr(ax, f"{name}axis")
        if _ALONG.get(view) == name:
            axis.set_ticklabels([])
            axis.label.set_visible(False)
        else:
            axis.set_label_text(f"{name} (mm)")


def legend_handles(n_contacts: int = 1, with_object: bool = True):
    """Legend entries: each finger's colour, the palm, the object, the contact markers."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Patch(color=FINGER_COLOURS[f], label=f) for f in FINGER_NAMES]
    handles.append(Patch(color=PALM_COLOUR, label="palm"))
    if with_object:
        handles.append(Patch(color=OBJECT_COLOUR, label="object"))
    if n_contacts:
        handles += [Line2D([], [], marker="x", color="k", ls="none", label="contact target"),
                    Line2D([], [], marker="o", mfc="none", mec="k", ls="none",
                           label="reached by the body")]
    return handles


def plot_plan(plan, obj, hand: Hand, path=None, views=("contacts", "front", "side", "top"),
              title=None):
    """Shaded 3-D renders of the planned grasp in ``views`` (see :data:`VIEWS`); saved to
    ``path`` if given. Returns the figure."""
    plt = pyplot(path is not None)

    from handsym.grasp.planner import other_hand

    if not plan.reachable:
        raise ValueError("the plan is not reachable: there is no posture to draw")
    bad = [v for v in views if v not in VIEWS]
    if bad:
        raise ValueError(f"unknown view {bad[0]!r}; valid: {', '.join(VIEWS)}")
    hands, contacts = [], []
    for hg in plan.hand_grasps:
        h = hand if hg.side == hand.side else other_hand(hand)
        hands.append((h.with_wrist_pose(hg.world_T_wrist), hg.q))
        contacts += [(c.target, c.achieved) for c in hg.contacts]
    rows = 2 if len(views) == 4 else 1
    cols = len(views) // rows
    fig = plt.figure(figsize=(5.0 * cols, 5.0 * rows + 0.6))
    for k, view in enumerate(views):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        draw_scene(ax, obj, hands, view, contacts=contacts)
        ax.set_title(f"{view} view")
    fig.legend(handles=legend_handles(len(contacts)), loc="lower center",
               ncol=(len(FINGER_NAMES) + 4 + 1) // 2 if cols < 3 else len(FINGER_NAMES) + 4,
               fontsize=8, frameon=False)
    fig.suptitle(title or f"{plan.object}, task {plan.task}: {plan.action} on the {plan.part} "
                 f"({plan.hands} hand{'s' if plan.hands > 1 else ''})")
    return finish(fig, path, dpi=110, rect=(0, 0.06, 1, 1))


def plot_body(hand: Hand, q=None, path=None, views=("oblique", "top", "side"), title=None):
    """Shaded 3-D renders of the hand's body alone in posture ``q`` (default neutral), in
    the wrist frame placed by ``hand.wrist_pose``. Returns the figure."""
    plt = pyplot(path is not None)
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    q = hand.neutral_posture if q is None else q
    meshes = _body_meshes(hand, q)
    fig = plt.figure(figsize=(4.6 * len(views), 5.0))
    for k, view in enumerate(views):
        camera = VIEWS[view] or VIEWS["oblique"]
        light = _direction(*camera)
        ax = fig.add_subplot(1, len(views), k + 1, projection="3d")
        parts = [_faces(m, PALM_COLOUR if n == "palm" else FINGER_COLOURS[n.split("_")[0]],
                        light) for n, m in meshes.items()]
        tris = np.concatenate([t for t, _ in parts])
        cols = np.concatenate([c for _, c in parts])
        ax.add_collection3d(Poly3DCollection(tris, facecolors=cols, edgecolors=cols,
                                             linewidths=0.3))
        lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
        _equal_box(ax, lo, hi)
        _camera(ax, view, camera)
        ax.set_title(f"{view} view")
    fig.legend(handles=legend_handles(0, with_object=False), loc="lower center",
               ncol=len(FINGER_NAMES) + 1, fontsize=8, frameon=False)
    fig.suptitle(title or f"the body of a {hand.side} hand, HL = {hand.hl:g} mm, HB = "
                          f"{hand.hb:g} mm")
    return finish(fig, path, dpi=110, rect=(0, 0.06, 1, 1))
