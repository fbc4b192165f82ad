"""Objects on the ground: convex solids drawn by the slab method, and facets as flat solids.

Every object is a convex solid, the intersection of half-spaces grouped into *slabs*: a slab is a
unit normal n with up to two faces, ``n·r <= d_hi`` (face 2j, outward normal +n) and
``n·r >= d_lo`` (face 2j + 1, outward normal -n); either may be open (None). The two faces of a
slab share G = n·V, so the hardware forms one dot product per slab and divides both offsets by
it. A ``box`` is three slabs; a ``solid`` pairs its opposite planes into slabs and gives each
other plane a slab with one open face; a ``facet`` is a flat solid, its plane a slab whose two
faces coincide (d_lo = d_hi), bounded by one slab per edge (or per pair of parallel edges) at
right angles to it. A horizontal slab, n = (0, 1, 0) exactly, always comes first, so that the
hardware's object units may take G = V_y for it without a multiplier.

The ray r_h + lambda·V is inside the solid from its entry, the largest lambda over the faces it
enters (G·side < 0), to its exit, the smallest over the faces it leaves; it hits where the entry
is positive and no later than the exit, and the visible face is the entry's. A ray parallel to a
face (G = 0) is inside it or outside it for all lambda.
"""

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .formats import POSITION_LIMIT_M

__all__ = ["Slab", "Solid", "ObjectError", "box", "solid", "facet", "unit_plane", "OBJECT_LIMIT",
           "SLAB_LIMIT", "FACET_VERTEX_LIMIT", "COPLANAR_M", "MIN_SIZE_M", "SHARPEST_DEG"]


#: The most objects a scene lists, and the most slabs (face pairs) one object has: each object is
#: drawn by an object unit of its own, with one dot product and two dividers per slab.
OBJECT_LIMIT = 8
SLAB_LIMIT = 8
#: The most vertices of a facet's polygon: its plane and one slab per edge fit the slab limit.
FACET_VERTEX_LIMIT = SLAB_LIMIT - 1
#: A facet's vertices must lie this close to one plane, in metres.
COPLANAR_M = 1e-3
#: The smallest extent of a solid and the shortest edge of a facet, in metres.
MIN_SIZE_M = 0.01
#: The sharpest corner or edge of a solid or facet, as the angle of an edge (``_edge_angle``), in
#: degrees: near a sharper one, a point within the plane bound of every face may lie more than
#: 1/sin(SHARPEST_DEG/2) times that bound from the object (docs/objects.md).
SHARPEST_DEG = 1.0
#: A corner keeps every half-space, and lies on a face, to within this distance, in metres.
_CORNER_M = 1e-6
#: Two unit normals this close to opposite share a slab.
_PARALLEL = 1e-12


class ObjectError(ValueError):
    """An object that cannot be drawn; ``field`` is the field at fault, relative to the object's
    table, and the message names the value and what is allowed."""

    def __init__(self, field, message):
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class Slab:
    """``d_lo <= n·r <= d_hi`` with a unit normal n; an open side is None."""
    normal: tuple
    d_hi: float = None
    d_lo: float = None

    @property
    def horizontal(self):
        return tuple(self.normal) == (0.0, 1.0, 0.0)

    def faces(self):
        """(face index within the slab, outward unit normal, d) of each closed face: the face
        is the plane outward·r = d, the solid on the side outward·r <= d."""
        n = np.asarray(self.normal, dtype=np.float64)
        faces = []
        if self.d_hi is not None:
            faces.append((0, n, self.d_hi))
        if self.d_lo is not None:
            faces.append((1, -n, -self.d_lo))
        return faces


@dataclass(frozen=True)
class Solid:
    """A convex object: ``kind`` is ``"box"``, ``"solid"`` or ``"facet"``; ``slabs`` holds a
    horizontal slab first, if it has one; ``vertices`` are its corners (a facet's polygon)."""
    kind: str
    slabs: tuple
    vertices: tuple

    def faces(self):
        """(face index 2j + side, outward unit normal, d) of every closed face."""
        return [(2 * j + side, n, d) for j, slab in enumerate(self.slabs)
                for side, n, d in slab.faces()]

    def outside(self, point):
        """max over the faces of outward·P - d: negative inside, the distance out of the
        nearest face's half-space outside; ``point`` has shape (..., 3)."""
        point = np.asarray(point, dtype=np.float64)
        return np.max(np.stack([point @ n - d for _, n, d in self.faces()]), axis=0)


def unit_plane(normal, d):
    """The plane ``normal``·r = ``d`` as written, with a unit normal: (n/|n|, d/|n|), n scaled
    first so that no square overflows or underflows; None if n is zero."""
    v = np.asarray(normal, dtype=np.float64)
    big = float(np.max(np.abs(v)))
    if big == 0:
        return None
    v = v / big
    norm = float(np.linalg.norm(v))
    return v / norm, float(d) / big / norm


def _unit(vector):
    """``vector`` over its length (:func:`unit_plane`); None if zero."""
    plane = unit_plane(vector, 0.0)
    return None if plane is None else plane[0]


def _ordered(slabs):
    """The slabs with a horizontal one first (the first that is), the others in order."""
    slabs = list(slabs)
    first = next((j for j, s in enumerate(slabs) if s.horizontal), None)
    if first is not None:
        slabs.insert(0, slabs.pop(first))
    return tuple(slabs)


def _vertices(planes):
    """The corners of {r: n_i·r <= d_i}: every point where three planes meet that keeps all the
    half-spaces (within a micrometre), duplicates merged."""
    found = []
    for i in range(len(planes)):
        for j in range(i + 1, len(planes)):
            for k in range(j + 1, len(planes)):
                m = np.array([planes[i][0], planes[j][0], planes[k][0]])
                if abs(np.linalg.det(m)) < 1e-9:
                    continue
                p = np.linalg.solve(m, np.array([planes[i][1], planes[j][1], planes[k][1]]))
                if all(float(n @ p) - d <= _CORNER_M for n, d in planes) and \
                        not any(np.linalg.norm(p - q) < 1e-6 for q in found):
                    found.append(p)
    return found


def _unbounded_direction(normals):
    """A direction u with n_i·u <= 0 for every normal, along which the solid is unbounded, or
    None. With normals of rank 3 the cone of such u is pointed, so if it is not {0} it has an
    edge, the line where two of the planes n_i·u = 0 meet; with rank 2 or less it holds a line."""
    normals = [np.asarray(n) for n in normals]
    if np.linalg.matrix_rank(np.array(normals), tol=1e-9) < 3:
        return np.linalg.svd(np.array(normals))[2][-1]
    for i in range(len(normals)):
        for j in range(i + 1, len(normals)):
            edge = np.cross(normals[i], normals[j])
            if np.linalg.norm(edge) < 1e-12:
                continue
            for u in (edge, -edge):
                u = u / np.linalg.norm(u)
                if all(float(n @ u) <= 1e-12 for n in normals):
                    return u
    return None


def _width(corners, normals):
    """The least extent of the convex hull of ``corners`` over every direction: it is found
    across a face (along its normal) or across two edges (along their common perpendicular),
    the edges running along the cross products of two faces' normals."""
    edges = [np.cross(a, b) for i, a in enumerate(normals) for b in normals[i + 1:]]
    edges = [e for e in edges if np.linalg.norm(e) > 1e-12]
    directions = list(normals) + [np.cross(a, b) for i, a in enumerate(edges)
                                  for b in edges[i + 1:]]
    directions = np.array([d / np.linalg.norm(d) for d in directions
                           if np.linalg.norm(d) > 1e-12])
    extent = np.ptp(np.array(corners) @ directions.T, axis=0)
    return float(extent.min())


def _pair(planes):
    """Slabs from half-spaces (unit n, d): opposite normals share one; a face looking straight
    down is the lower face of a horizontal slab."""
    slabs, used = [], set()
    for i, (n, d) in enumerate(planes):
        if i in used:
            continue
        used.add(i)
        partner = next((j for j in range(i + 1, len(planes)) if j not in used
                        and np.max(np.abs(planes[j][0] + n)) < _PARALLEL), None)
        other = None if partner is None else -float(planes[partner][1])
        if partner is not None:
            used.add(partner)
        if tuple(n) == (0.0, -1.0, 0.0):
            slabs.append(Slab((0.0, 1.0, 0.0), d_hi=None if other is None else -other,
                              d_lo=-float(d)))
        else:
            slabs.append(Slab(tuple(float(x) for x in n), d_hi=float(d), d_lo=other))
    return slabs


def _edge_angle(normals):
    """The sharpness of the corner where faces of these outward unit normals meet, as the angle
    of an edge as sharp, in degrees: 2·asin(h), h the distance from the origin to the normals'
    convex hull. Near the corner a point within e of every face's half-space lies within e/h of
    the solid (Hoffman's bound), and near an edge of angle theta, whose two normals are
    pi - theta apart, h = sin(theta/2) and the bound is reached. The hull's point nearest the
    origin is the origin's projection onto a normal, a segment or a triangle of them, where it
    falls inside; the origin itself is outside the hull at a corner of a solid that is not
    flat."""
    points = [np.asarray(n, dtype=np.float64) for n in normals]
    nearest = min(float(np.linalg.norm(p)) for p in points)
    for a, b in itertools.combinations(points, 2):
        e = b - a
        t = -(a @ e) / (e @ e) if e @ e > 0 else 0.0
        if 0 < t < 1:
            nearest = min(nearest, float(np.linalg.norm(a + t * e)))
    for a, b, c in itertools.combinations(points, 3):
        e = np.array([b - a, c - a])
        gram = e @ e.T
        if np.linalg.det(gram) <= 1e-12:
            continue
        w = np.linalg.solve(gram, -(e @ a))
        if w.min() > 0 and w.sum() < 1:
            nearest = min(nearest, float(np.linalg.norm(a + w @ e)))
    return math.degrees(2 * math.asin(min(nearest, 1.0)))


def _check_sharpness(field, kind, corners):
    """Refuse an object with a corner sharper than :data:`SHARPEST_DEG`; ``corners`` holds
    (where, the outward unit normals of the faces meeting there) per corner, ``where`` naming
    the corner in the message. On a tie the first corner is named."""
    angle, where = min(((_edge_angle(normals), where) for where, normals in corners),
                       key=lambda corner: corner[0])
    if angle < SHARPEST_DEG:
        raise ObjectError(field, f"the {kind} is too sharp: {where} it is as sharp as an edge "
                                 f"of {angle:.3g}°, and the least allowed is {SHARPEST_DEG:g}°")


def _listed(indices):
    """The indices in words: "0, 1 and 3"."""
    *rest, last = (str(i) for i in indices)
    return f"{', '.join(rest)} and {last}" if rest else last


def _check_slabs(slabs, field):
    if len(slabs) > SLAB_LIMIT:
        raise ObjectError(field, f"{len(slabs)} slabs (pairs of opposite faces, or single "
                                 f"faces): an object has at most {SLAB_LIMIT}")


def box(center, size, yaw_deg):
    """A box of ``size`` (x, y, z extents, metres) about ``center``, its x and z axes turned by
    ``yaw_deg`` about the vertical as the aircraft's yaw turns them (eq. 17)."""
    for i, extent in enumerate(size):
        if not extent >= MIN_SIZE_M:
            raise ObjectError("size_m", f"must be 3 extents of at least {MIN_SIZE_M:g} m, "
                                        f"not {extent!r} in {['x', 'y', 'z'][i]}")
    yaw = math.radians(yaw_deg)
    axes = (np.array([math.cos(yaw), 0.0, -math.sin(yaw)]), np.array([0.0, 1.0, 0.0]),
            np.array([math.sin(yaw), 0.0, math.cos(yaw)]))
    c = np.asarray(center, dtype=np.float64)
    slabs = [Slab(tuple(float(x) for x in axis), d_hi=float(axis @ c + extent / 2),
                  d_lo=float(axis @ c - extent / 2)) for axis, extent in zip(axes, size)]
    corners = tuple(c + sum(sign * extent / 2 * axis
                            for sign, extent, axis in zip(signs, size, axes))
                    for signs in itertools.product((-1, 1), repeat=3))
    return Solid("box", _ordered(slabs), corners)


def solid(planes):
    """The convex solid {r: n_i·r <= d_i} of ``planes``, each (n, d) with n not zero."""
    unit = []
    for i, (n, d) in enumerate(planes):
        plane = unit_plane(n, d)
        if plane is None:
            raise ObjectError(f"planes[{i}]", "the normal is zero; a plane [n_x, n_y, n_z, d_m] "
                                              "needs a normal n that is not zero")
        u, offset = plane
        if abs(offset) > POSITION_LIMIT_M:
            raise ObjectError(f"planes[{i}]", f"the plane is {abs(offset):.6g} m from the "
                                              f"origin; it must be within {POSITION_LIMIT_M:g} m")
        unit.append((u, offset))
    if len(unit) < 4:
        raise ObjectError("planes", f"{len(unit)} planes: a bounded solid needs at least 4")
    direction = _unbounded_direction([n for n, _ in unit])
    if direction is not None:
        raise ObjectError("planes", f"the solid is unbounded: it runs to infinity along "
                                    f"{[round(float(x), 4) for x in direction]!r}")
    corners = _vertices(unit)
    if not corners:
        raise ObjectError("planes", "the solid is empty: no point keeps every half-space")
    if len(corners) < 4 or _width(corners, [n for n, _ in unit]) < MIN_SIZE_M:
        raise ObjectError("planes", f"the solid is flat: it must be at least {MIN_SIZE_M:g} m "
                                    f"thick in every direction (a facet draws a flat polygon)")
    meeting = [[i for i, (n, d) in enumerate(unit) if abs(float(n @ c) - d) <= _CORNER_M]
               for c in corners]
    _check_sharpness("planes", "solid", [(f"where planes {_listed(m)} meet",
                                          [unit[i][0] for i in m]) for m in meeting])
    slabs = _pair(unit)
    _check_slabs(slabs, "planes")
    return Solid("solid", _ordered(slabs), tuple(corners))


def facet(vertices):
    """The convex polygon of ``vertices`` (in order, either way round), a flat solid."""
    v = np.asarray(vertices, dtype=np.float64)
    count = len(v)
    if not 3 <= count <= FACET_VERTEX_LIMIT:
        raise ObjectError("vertices_m", f"{count} vertices: a facet has 3 to "
                                        f"{FACET_VERTEX_LIMIT}")
    for i in range(count):
        for j in range(i + 1, count):
            if np.linalg.norm(v[i] - v[j]) < MIN_SIZE_M:
                raise ObjectError("vertices_m", f"vertices {i} and {j} are "
                                                f"{np.linalg.norm(v[i] - v[j]):.3g} m apart; "
                                                f"they must be at least {MIN_SIZE_M:g} m apart")
    edges = np.roll(v, -1, axis=0) - v
    for i, edge in enumerate(edges):
        if np.linalg.norm(edge) < MIN_SIZE_M:
            raise ObjectError("vertices_m", f"vertices {i} and {(i + 1) % count} are "
                                            f"{np.linalg.norm(edge):.3g} m apart; edges must be "
                                            f"at least {MIN_SIZE_M:g} m long")
    # Newell's normal, upward where the polygon is not vertical.
    normal = np.sum(np.cross(v, np.roll(v, -1, axis=0)), axis=0)
    if np.linalg.norm(normal) < MIN_SIZE_M ** 2:
        raise ObjectError("vertices_m", "the vertices are in a line: a facet encloses an area")
    normal = _unit(normal)
    if normal[1] < 0 or (normal[1] == 0 and (normal[0], normal[2]) < (0, 0)):
        normal = -normal
    if np.ptp(v[:, 1]) <= 1e-9 * max(1.0, float(np.max(np.abs(v[:, 1])))):
        normal = np.array([0.0, 1.0, 0.0])
    centre = v.mean(axis=0)
    d = float(normal @ centre)
    off = np.abs(v @ normal - d)
    if np.max(off) > COPLANAR_M:
        worst = int(np.argmax(off))
        raise ObjectError("vertices_m", f"the vertices are not coplanar: vertex {worst} is "
                                        f"{off[worst]:.4g} m from their mean plane; "
                                        f"the most allowed is {COPLANAR_M:g} m")
    turns = np.cross(edges, np.roll(edges, -1, axis=0)) @ normal
    if not (np.all(turns > 0) or np.all(turns < 0)):
        raise ObjectError("vertices_m", "the polygon is not convex: its edges must all turn "
                                        "the same way, with no three vertices in a line")
    # Each edge's outward normal in the plane, and its offset through the edge.
    sides = []
    for i in range(count):
        m = _unit(np.cross(edges[i], normal))
        if m @ (centre - v[i]) > 0:
            m = -m
        sides.append((m, float(m @ v[i])))
    # At vertex i: the plane (its upper face; the lower one mirrors it) and edges i - 1 and i.
    _check_sharpness("vertices_m", "facet", [(f"at vertex {i}", [normal, sides[i - 1][0],
                                                                 sides[i][0]])
                                             for i in range(count)])
    slabs = [Slab(tuple(float(x) for x in normal), d_hi=d, d_lo=d)] + _pair(sides)
    _check_slabs(slabs, "vertices_m")
    return Solid("facet", _ordered(slabs), tuple(v))
