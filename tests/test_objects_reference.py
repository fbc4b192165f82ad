"""The float reference's objects against brute force, from the half-spaces the test built them of.

A box or solid: each ray is sampled densely across the object's bounding sphere against its
planes' inequalities n·r <= d, and the first inside sample refined by bisection; a ray whose
deepest sample is within a sample step of the surface grazes it and is not judged. A facet has
no inside to sample: the ray meets its plane, and a point-in-polygon test of the test's own
decides. Then trace_float on a small frame: a runway on the ground, a hangar, a wall.
"""

import math
import re
import tomllib

import numpy as np
import pytest
from scipy.optimize import nnls
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError
from scipy.spatial.transform import Rotation

from golden import objects
from golden.reference import object_lambda, trace_float
from golden.scene import DEFAULT_SCENE_TOML, parse_scene, resized


SAMPLES = 20000
#: Agreement of lambda, as a distance along the ray, and of a point with a plane, in metres.
TOLERANCE_M = 1e-9
NAN = float("nan")


def unit_planes(planes):
    """(normals, offsets) of half-spaces n·r <= d given as rows [n_x, n_y, n_z, d], scaled so
    that each normal has unit length: the residual n·r - d is then a distance in metres."""
    planes = np.asarray(planes, dtype=np.float64)
    norms = np.linalg.norm(planes[:, :3], axis=1)
    return planes[:, :3] / norms[:, None], planes[:, 3] / norms


def residual(planes, eye, view, lam):
    """max over the planes of n·r - d at r = eye + lam·V: positive outside, <= 0 inside;
    ``view`` (R, 3), ``lam`` (R, ...)."""
    normals, offsets = unit_planes(planes)
    at_eye = normals @ eye - offsets
    slope = (view @ normals.T).reshape(len(view), *(1,) * (lam.ndim - 1), len(offsets))
    res = np.full(lam.shape, -np.inf)
    for j in range(len(offsets)):
        np.maximum(res, at_eye[j] + lam * slope[..., j], out=res)
    return res


def brute_force_entry(planes, eye, view, center, radius, chunk=128):
    """Per ray, (entry lambda, decided): the first lambda where eye + lambda·V keeps every
    half-space, NaN where it never does; ``decided`` is false for a ray that grazes the solid,
    its deepest sample within one sample step of the surface. The solid lies within ``radius``
    of ``center``, and the eye outside that sphere."""
    if len(view) > chunk:
        parts = [brute_force_entry(planes, eye, view[i:i + chunk], center, radius)
                 for i in range(0, len(view), chunk)]
        return tuple(np.concatenate(x) for x in zip(*parts))
    rel = eye - center
    a = np.einsum("ij,ij->i", view, view)
    b = view @ rel
    disc = b * b - a * (rel @ rel - (1.001 * radius) ** 2)
    root = np.sqrt(np.maximum(disc, 0.0))
    near, far = np.maximum((-b - root) / a, 0.0), np.maximum((-b + root) / a, 0.0)
    lam = near[:, None] + (far - near)[:, None] * np.linspace(0.0, 1.0, SAMPLES)[None, :]
    res = residual(planes, eye, view, lam)
    depth = res.min(axis=1)
    slack = (far - near) / (SAMPLES - 1) * np.sqrt(a)
    hit = (disc > 0) & (depth < -1e-9)
    decided = hit | (disc <= 0) | (depth > slack + 1e-9)
    first = np.argmax(res <= 0, axis=1)
    rows = np.arange(len(view))
    assert np.all(first[hit] > 0), "the bounding sphere's near side is inside the solid"
    lo, hi = lam[rows, np.maximum(first - 1, 0)], lam[rows, first]
    for _ in range(80):
        mid = (lo + hi) / 2
        inside = residual(planes, eye, view, mid) <= 0
        hi, lo = np.where(inside, mid, hi), np.where(inside, lo, mid)
    return np.where(hit, hi, np.nan), decided


def random_unit(rng, count=None):
    v = rng.normal(size=(3,) if count is None else (count, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def aimed_rays(rng, center, radius, corners, normal=None):
    """An eye 1.2 to 4 radii from ``center`` (at least 0.15 radians off the plane of
    ``normal``, if given), and view vectors of random lengths: 60 aimed at random points of the
    convex hull of ``corners``, 40 at random points of the bounding sphere, 10 in any
    direction."""
    while True:
        away = random_unit(rng)
        if normal is None or abs(away @ normal) > math.sin(0.15):
            break
    eye = center + radius * rng.uniform(1.2, 4.0) * away
    inside = rng.dirichlet(np.full(len(corners), 0.5), 60) @ np.asarray(corners)
    ball = center + radius * random_unit(rng, 40) * rng.random((40, 1)) ** (1 / 3)
    view = np.concatenate([inside - eye, ball - eye, random_unit(rng, 10)])
    return eye, view * rng.uniform(0.2, 5.0, (len(view), 1)) / np.linalg.norm(view, axis=1,
                                                                              keepdims=True)


def box_planes(center, size, yaw):
    """A box's planes in the documented face order: top, bottom, +x, -x, +z, -z, the x and z
    axes turned as R_Y(yaw) turns them."""
    x, y, z = Rotation.from_euler("y", yaw, degrees=True).as_matrix().T
    return [[*(side * axis), side * (axis @ center) + extent / 2]
            for axis, extent in ((y, size[1]), (x, size[0]), (z, size[2])) for side in (1, -1)]


def random_box(rng):
    """(golden's box, its planes in the documented face order, its centre)."""
    center = rng.uniform(-100.0, 100.0, 3)
    size = np.exp(rng.uniform(math.log(0.05), math.log(40.0), 3))
    yaw = rng.uniform(-360.0, 360.0)
    return objects.box(center, size, yaw), box_planes(center, size, yaw), center


def random_solid_planes(rng, directions=(5, 8), floor=False):
    """(planes, centre, radius): 5 to 8 ``directions``, half of them with the opposite one
    too, in random order, sometimes the vertical among them (with ``floor``, always the
    downward vertical, alone: a floor with no ceiling); each plane a random multiple of a
    half-space that keeps the sphere of ``radius`` about ``center`` and touches it or cuts
    into it."""
    center = rng.uniform(-100.0, 100.0, 3)
    radius = math.exp(rng.uniform(math.log(0.5), math.log(30.0)))
    directions = random_unit(rng, rng.integers(directions[0], directions[1] + 1))
    if floor:
        directions[0] = (0.0, -1.0, 0.0)
    elif rng.random() < 0.3:
        directions[0] = (0.0, 1.0, 0.0)
    directions = [s * u for k, u in enumerate(directions)
                  for s in ((1, -1) if rng.random() < 0.5 and not (floor and k == 0) else (1,))]
    planes = [[*(scale * u), scale * (u @ center + radius * rng.uniform(0.5, 1.0))]
              for u, scale in zip(directions, rng.uniform(0.2, 5.0, len(directions)))]
    return [planes[i] for i in rng.permutation(len(planes))], center, radius


def bounded(planes):
    """Whether the solid is bounded: True where the origin is strictly inside the hull of the
    unit normals (no direction u has n·u <= 0 for every n), False where it is outside or on it
    (as opposite pairs may put it), None where it is too near to call."""
    normals, _ = unit_planes(planes)
    try:
        hull = ConvexHull(normals)
    except QhullError:
        return False
    margin = -np.max(hull.equations[:, -1])
    return True if margin > 1e-6 else False if margin < 1e-12 else None


def random_solid(rng, floor=False):
    """(golden's solid, its planes, a point inside), drawing until golden accepts one; golden
    refuses the unbounded and the too sharp, which test_random_solids_are_refused_exactly_...
    judges."""
    while True:
        planes, center, _ = random_solid_planes(rng, floor=floor)
        expect = bounded(planes)
        try:
            obj = objects.solid([(p[:3], p[3]) for p in planes])
        except objects.ObjectError as e:
            # Too near to call (None): nearly unbounded, and so perhaps very sharp.
            allowed = {True: ["too sharp"], False: ["unbounded"],
                       None: ["unbounded", "too sharp"]}[expect]
            assert any(f"the solid is {why}" in str(e) for why in allowed), f"{e} for {planes!r}"
            continue
        assert expect is not False, f"unbounded {planes!r} accepted"
        return obj, planes, center


def corners(planes, inside):
    """The corners of the polytope of ``planes`` about the point ``inside``, as qhull finds
    them."""
    normals, offsets = unit_planes(planes)
    return HalfspaceIntersection(np.column_stack([normals, -offsets]), inside).intersections


def sharpest(planes, inside):
    """The sharpest corner of the polytope of ``planes`` as the angle of an edge as sharp
    (docs/objects.md), in degrees: at each corner qhull finds, 2·asin(h), h the distance from
    the origin to the hull of the unit normals of the planes through it, found as non-negative
    least squares with their weights' sum, 1, as a heavily weighted row."""
    normals, offsets = unit_planes(planes)
    worst = 180.0
    for corner in corners(planes, inside):
        through = normals[np.abs(normals @ corner - offsets) <= 1e-6]
        weight = 1e6
        w, _ = nnls(np.vstack([through.T, np.full(len(through), weight)]),
                    np.array([0.0, 0.0, 0.0, weight]))
        h = np.linalg.norm(through.T @ (w / w.sum()))
        worst = min(worst, math.degrees(2 * math.asin(min(h, 1.0))))
    return worst


def test_random_solids_are_refused_exactly_when_unbounded_or_too_sharp():
    # With 4 to 6 directions about half the solids are unbounded, and a few of the others have a
    # corner sharper than the limit.
    rng = np.random.default_rng(14)
    verdicts = {"unbounded": 0, "sharp": 0, "accepted": 0}
    for _ in range(300):
        planes, center, _ = random_solid_planes(rng, directions=(4, 6))
        expect = bounded(planes)
        if expect is None:
            continue
        angle = sharpest(planes, center) if expect else None
        if expect and abs(angle - objects.SHARPEST_DEG) < 1e-3:
            continue
        verdict = "unbounded" if not expect else \
            "sharp" if angle < objects.SHARPEST_DEG else "accepted"
        try:
            objects.solid([(p[:3], p[3]) for p in planes])
            assert verdict == "accepted", f"{verdict} {planes!r} accepted"
        except objects.ObjectError as e:
            why = {"unbounded": "unbounded", "sharp": "too sharp"}.get(verdict)
            assert why and f"the solid is {why}" in str(e), f"{e} for {verdict} {planes!r}"
            if verdict == "sharp":
                # golden's angle, printed to 3 digits, is the test's own.
                found = re.search(r"as sharp as an edge of ([0-9.e-]+)°", str(e))
                assert float(found[1]) == pytest.approx(angle, rel=5e-3), (str(e), angle)
        verdicts[verdict] += 1
    assert verdicts["unbounded"] >= 50 and verdicts["accepted"] >= 50 and verdicts["sharp"] >= 1


def face_plane(obj, face, planes):
    """The index into ``planes`` of golden's ``face``: its outward normal and offset, which must
    be one of the planes the object was built of."""
    normal, d = next((n, d) for index, n, d in obj.faces() if index == face)
    normals, offsets = unit_planes(planes)
    match = np.flatnonzero((np.max(np.abs(normals - normal), axis=1) < 1e-9)
                           & (np.abs(offsets - d) < 1e-9))
    assert len(match) >= 1, f"face {face} ({normal}, {d}) is none of the planes"
    return match[0]


RANDOM_SOLIDS = {"box": random_box, "solid": random_solid,
                 "floor": lambda rng: random_solid(rng, floor=True)}


@pytest.mark.parametrize("kind, seed, count", [("box", 11, 24), ("solid", 12, 24),
                                               ("floor", 15, 12)])
def test_solids_match_brute_force_sampling(kind, seed, count):
    rng = np.random.default_rng(seed)
    judged = grazing = hits = floor_hits = 0
    for _ in range(count):
        obj, planes, center = RANDOM_SOLIDS[kind](rng)
        if kind == "floor":
            # The floor, -s·y <= -s·h with no partner, is the open-topped slab y >= h, first.
            floor, = (p for p in planes if p[0] == p[2] == 0)
            assert obj.slabs[0].normal == (0.0, 1.0, 0.0) and obj.slabs[0].d_hi is None
            assert obj.slabs[0].d_lo == pytest.approx(floor[3] / floor[1], rel=1e-15)
        normals, offsets = unit_planes(planes)
        hull = corners(planes, center)
        # golden's corners are the polytope's.
        assert all(np.min(np.linalg.norm(hull - v, axis=1)) < 1e-6 for v in obj.vertices)
        assert all(np.min(np.linalg.norm(np.array(obj.vertices) - c, axis=1)) < 1e-6
                   for c in hull)
        radius = np.max(np.linalg.norm(hull - center, axis=1))
        eye, view = aimed_rays(rng, center, radius, hull)
        lam, face = object_lambda(obj, eye, view)
        expected, decided = brute_force_entry(planes, eye, view, center, radius)
        length = np.linalg.norm(view, axis=1)
        # Wherever golden hits, decided or not, its point keeps every half-space.
        hit = ~np.isnan(lam)
        assert np.all(residual(planes, eye, view[hit], lam[hit]) <= TOLERANCE_M)
        assert np.all((face >= 0) == hit)
        for r in np.flatnonzero(decided):
            if np.isnan(expected[r]):
                assert np.isnan(lam[r]), (planes, eye, view[r])
                continue
            assert abs(lam[r] - expected[r]) * length[r] <= TOLERANCE_M, (planes, eye, view[r])
            # The face is entered, and the entry point lies on its plane: for a box, the plane
            # of the documented number (top, bottom, +x, -x, +z, -z after the yaw).
            j = face[r] if kind == "box" else face_plane(obj, face[r], planes)
            point = eye + expected[r] * view[r]
            assert abs(normals[j] @ point - offsets[j]) <= TOLERANCE_M, (planes, eye, view[r])
            assert normals[j] @ view[r] < 0
            hits += 1
            floor_hits += kind == "floor" and face[r] == 1
        judged += decided.sum()
        grazing += (~decided).sum()
    assert grazing <= 0.01 * judged
    assert hits >= 0.3 * judged
    assert kind != "floor" or floor_hits >= 0.05 * judged


def random_facet(rng):
    """(golden's facet, its plane (unit normal, d), the polygon in the plane's coordinates,
    anticlockwise, the map from them to space, and the vertices in space): 3 to 7 vertices on
    an ellipse, regular or at random angles, in a horizontal, vertical or random plane, listed
    either way round."""
    center = rng.uniform(-100.0, 100.0, 3)
    turn = rng.uniform(0.0, 2 * math.pi)
    e1 = np.array([math.cos(turn), 0.0, math.sin(turn)])
    plane = rng.choice(["horizontal", "vertical", "tilted"])
    if plane == "horizontal":
        e2 = np.array([-math.sin(turn), 0.0, math.cos(turn)])
    elif plane == "vertical":
        e2 = np.array([0.0, 1.0, 0.0])
    else:
        e1, e2, _ = Rotation.random(random_state=rng).as_matrix().T
    count = rng.integers(3, 8)
    if rng.random() < 0.3:
        gaps = np.full(count, 1.0)
    else:
        gaps = 0.3 + rng.random(count)
    angles = rng.uniform(0, 2 * math.pi) + np.cumsum(gaps) / gaps.sum() * 2 * math.pi
    semi = np.exp(rng.uniform(math.log(1.0), math.log(50.0), 2))
    polygon = np.column_stack([semi[0] * np.cos(angles), semi[1] * np.sin(angles)])
    vertices = [center + u * e1 + v * e2 for u, v in polygon]
    obj = objects.facet(vertices if rng.random() < 0.5 else vertices[::-1])
    normal = np.cross(e1, e2)
    return obj, (normal, normal @ center), polygon, (center, e1, e2), vertices


def inside_polygon(polygon, points):
    """The least distance inside the edges of an anticlockwise convex polygon: negative
    outside."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    rel = points[:, None, :] - polygon[None, :, :]
    cross = edges[None, :, 0] * rel[..., 1] - edges[None, :, 1] * rel[..., 0]
    return np.min(cross / np.linalg.norm(edges, axis=1), axis=1)


def test_facets_match_a_ray_plane_intersection_and_point_in_polygon():
    rng = np.random.default_rng(13)
    judged = grazing = hits = 0
    for _ in range(40):
        obj, (normal, d), polygon, (center, e1, e2), vertices = random_facet(rng)
        radius = np.max(np.linalg.norm(np.array(vertices) - center, axis=1))
        eye, view = aimed_rays(rng, center, radius, vertices, normal)
        lam, face = object_lambda(obj, eye, view)
        g = view @ normal
        with np.errstate(divide="ignore", invalid="ignore"):
            meet = (d - normal @ eye) / g
        point = eye + meet[:, None] * view
        margin = inside_polygon(polygon, np.column_stack([(point - center) @ e1,
                                                          (point - center) @ e2]))
        margin = np.where((g != 0) & (meet > 0), margin, -np.inf)
        decided = np.abs(margin) > TOLERANCE_M
        hit = decided & (margin > 0)
        assert np.all(np.isnan(lam[decided & ~hit])) and np.all(face[decided & ~hit] == -1)
        assert np.all(np.abs(lam[hit] - meet[hit]) * np.linalg.norm(view[hit], axis=1)
                      <= TOLERANCE_M)
        # The face is one of the facet's plane's two, the one the eye is in front of.
        faces = {index: (n, f) for index, n, f in obj.faces()}
        for r in np.flatnonzero(hit):
            n, f = faces[face[r]]
            side = 1.0 if n @ normal > 0 else -1.0
            assert np.max(np.abs(n - side * normal)) < 1e-9 and abs(f - side * d) < 1e-9
            assert n @ eye > f
        judged += decided.sum()
        grazing += (~decided).sum()
        hits += hit.sum()
    assert grazing <= 0.01 * judged
    assert hits >= 0.3 * judged


@pytest.mark.parametrize("eye, view, lam, face", [
    # Along x at the height of the cube, and into its -x face; V of any length.
    ((-5.0, 0.5, 0.5), (1.0, 0.0, 0.0), 4.0, 3),
    ((-5.0, 0.5, 0.5), (2.0, 0.0, 0.0), 2.0, 3),
    # Straight down onto the top, straight up onto the bottom, along -z onto the +z face.
    ((0.5, 5.0, -0.5), (0.0, -1.0, 0.0), 4.0, 0),
    ((0.5, -5.0, -0.5), (0.0, 1.0, 0.0), 4.0, 1),
    ((0.5, 0.5, 5.0), (0.0, 0.0, -1.0), 4.0, 4),
    # Parallel to faces whose slabs they run outside: over the top, beside it.
    ((-5.0, 1.5, 0.0), (1.0, 0.0, 0.0), NAN, -1),
    ((-5.0, 0.0, -3.0), (1.0, 0.0, 0.0), NAN, -1),
    ((0.0, 5.0, 1.5), (0.0, -1.0, 0.0), NAN, -1),
])
def test_rays_parallel_to_a_cubes_faces(eye, view, lam, face):
    # The cube |x|, |y|, |z| <= 1: G = 0 exactly for the faces these rays run beside.
    cube = objects.box([0.0, 0.0, 0.0], [2.0, 2.0, 2.0], 0.0)
    got_lam, got_face = object_lambda(cube, np.array(eye), np.array([view]))
    assert np.array_equal(got_lam, [lam], equal_nan=True) and got_face.tolist() == [face]


@pytest.mark.parametrize("eye, view, lam, face", [
    # Down onto the runway from above and up onto it from below: faces 0 and 1 of its plane.
    ((500.0, 10.0, 0.0), (0.0, -1.0, 0.0), 10.0, 0),
    ((500.0, -10.0, 0.0), (0.0, 1.0, 0.0), 10.0, 1),
    # Level, over it and along it: parallel to the plane, never on it.
    ((500.0, 10.0, 0.0), (1.0, 0.0, 0.0), NAN, -1),
    ((50.0, 10.0, 0.0), (1.0, 0.0, 0.0), NAN, -1),
    ((500.0, 10.0, -50.0), (0.0, 0.0, 1.0), NAN, -1),
])
def test_rays_parallel_to_a_runway(eye, view, lam, face):
    runway = objects.facet(RUNWAY)
    got_lam, got_face = object_lambda(runway, np.array(eye), np.array([view]))
    assert np.array_equal(got_lam, [lam], equal_nan=True) and got_face.tolist() == [face]


@pytest.mark.parametrize("eye, view, lam, face", [
    # Up into the base, face 1, the lower face of the horizontal slab 0.
    ((0.25, -5.0, 0.25), (0.0, 1.0, 0.0), 5.0, 1),
    # Down onto the side x + y <= 1 (slab 1, face 2) at y = 0.5, the other sides entered
    # higher; along x into the side -x + y <= 1 (slab 2, face 4) at x = -0.5.
    ((0.5, 5.0, 0.0), (0.0, -1.0, 0.0), 4.5, 2),
    ((-5.0, 0.5, 0.0), (1.0, 0.0, 0.0), 4.5, 4),
    # Level under the base: parallel to it, outside it.
    ((-5.0, -0.5, 0.0), (1.0, 0.0, 0.0), NAN, -1),
])
def test_rays_into_a_pyramid_on_its_base(eye, view, lam, face):
    # Apex (0, 1, 0) over the square |x|, |z| <= 1 on the ground, the base first.
    pyramid = objects.solid([((0, -1, 0), 0), ((1, 1, 0), 1), ((-1, 1, 0), 1), ((0, 1, 1), 1),
                             ((0, 1, -1), 1)])
    got_lam, got_face = object_lambda(pyramid, np.array(eye), np.array([view]))
    assert got_face.tolist() == [face]
    assert np.allclose(got_lam, [lam], rtol=1e-15, atol=0, equal_nan=True)


# A block 2 m square and 2 m tall on the ground, a corner cut off by x + y <= 2.5, its planes
# written in an order and at scales that exercise every rule of docs/objects.md's face numbers:
# (plane, a point inside its face by hand, its documented face). The floor, y >= 0, looks
# straight down and starts the horizontal slab as its side 1, its partner y <= 2 side 0, and
# that slab goes first; x <= 1 then starts slab 1 with x >= -1 its partner, z <= 1 slab 2 with
# z >= -1, and the cut, with no partner, slab 3.
BLOCK = [([1, 0, 0, 1], (1.0, 0.5, 0.0), 2),
         ([0, 0, 2, 2], (0.0, 1.0, 1.0), 4),
         ([0, -1, 0, 0], (0.0, 0.0, 0.0), 1),
         ([-1, 0, 0, 1], (-1.0, 1.0, 0.0), 3),
         ([0, 3, 0, 6], (-0.5, 2.0, 0.0), 0),
         ([0, 0, -1, 1], (0.0, 1.0, -1.0), 5),
         ([1, 1, 0, 2.5], (0.75, 1.75, 0.0), 6)]
# Facets: (vertices, a point inside, the normal a ray comes from for face 0, its faces from that
# side and from the other). A square on the ground, and a triangle in x + y = 10 either way
# round: face 0 seen from above. A vertical triangle in x = 5 with no level edge: face 0 seen
# from +x. A wall in z = 0: its top and bottom edges make the first slab, horizontal, and its
# plane is slab 1, faces 2 (from +z) and 3.
TRIANGLE = [[10, 0, 0], [0, 10, 0], [5, 5, 10]]
FACETS = [([[0, 0, 0], [10, 0, 0], [10, 0, 10], [0, 0, 10]], (5.0, 0.0, 5.0), (0, 1, 0), (0, 1)),
          (TRIANGLE, (5.0, 5.0, 10 / 3), (1, 1, 0), (0, 1)),
          (TRIANGLE[::-1], (5.0, 5.0, 10 / 3), (1, 1, 0), (0, 1)),
          ([[5, 0, 0], [5, 4, 8], [5, 9, 1]], (5.0, 13 / 3, 3.0), (1, 0, 0), (0, 1)),
          ([[0, 0, 0], [10, 0, 0], [10, 5, 0], [0, 5, 0]], (5.0, 2.5, 0.0), (0, 0, 1), (2, 3))]


def test_a_solids_faces_are_numbered_as_documented():
    block = objects.solid([(p[:3], p[3]) for p, _, _ in BLOCK])
    normals, offsets = unit_planes([p for p, _, _ in BLOCK])
    for (plane, point, face), normal, offset in zip(BLOCK, normals, offsets):
        # The face of that number is the plane as written, and a ray into the point, along the
        # plane's inward normal from 5 m out, enters the block there through that face.
        index, = (i for i, n, d in block.faces() if np.allclose(n, normal, rtol=0, atol=1e-15)
                  and d == pytest.approx(offset, rel=1e-15))
        assert index == face, (plane, index)
        eye = np.asarray(point) + 5 * normal
        lam, got = object_lambda(block, eye, -2 * normal[None, :])
        assert got.tolist() == [face] and lam == pytest.approx([2.5], rel=1e-12), plane


@pytest.mark.parametrize("vertices, point, up, faces", FACETS)
def test_a_facets_faces_are_numbered_as_documented(vertices, point, up, faces):
    facet = objects.facet(vertices)
    normal = np.asarray(up, dtype=np.float64) / np.linalg.norm(up)
    for side, face in zip((1, -1), faces):
        eye = np.asarray(point) + 5 * side * normal
        lam, got = object_lambda(facet, eye, -side * normal[None, :])
        assert got.tolist() == [face] and lam == pytest.approx([5.0], rel=1e-12), side


# A small frame, 300 m of runway and a hangar beside it in view, the ground beyond, and a wall
# 500 m to the right reaching past the horizon.
HANGAR = dict(center=np.array([300.0, 10.0, 30.0]), size=np.array([40.0, 20.0, 30.0]), yaw=20.0)
RUNWAY = [[100.0, 0.0, -20.0], [2000.0, 0.0, -20.0], [2000.0, 0.0, 20.0], [100.0, 0.0, 20.0]]


def airfield():
    doc = resized(tomllib.loads(DEFAULT_SCENE_TOML), 64, 48)
    doc["aircraft"].update(position_m=[0.0, 30.0, 0.0], yaw_deg=0.0, pitch_deg=-8.0,
                           roll_deg=0.0)
    doc["surface"] = [dict(kind="horizontal", height_m=0.0),
                      dict(kind="plane", normal=[0.0, 0.0, 1.0], d_m=500.0)]
    doc["object"] = [dict(kind="box", center_m=HANGAR["center"].tolist(),
                          size_m=HANGAR["size"].tolist(), yaw_deg=HANGAR["yaw"]),
                     dict(kind="facet", vertices_m=RUNWAY)]
    return parse_scene(doc)


def test_trace_float_draws_a_runway_on_the_ground_and_a_hangar_hiding_it():
    scene = airfield()
    eye = scene.eye_position()
    view = (scene.view_vectors() @ scene.attitude().T).reshape(-1, 3)
    length = np.linalg.norm(view, axis=1)
    with np.errstate(divide="ignore"):
        ground = np.where(view[:, 1] < 0, -eye[1] / view[:, 1], np.inf)
        wall = np.where(view[:, 2] > 0, (500.0 - eye[2]) / view[:, 2], np.inf)
    # The runway is met where the ground is, within the rectangle: an exact tie.
    x, z = (eye[[0, 2]] + np.where(np.isfinite(ground), ground, 0.0)[:, None]
            * view[:, [0, 2]]).T
    margin = np.where(np.isfinite(ground),
                      np.minimum.reduce([x - 100.0, 2000.0 - x, z + 20.0, 20.0 - z]), -np.inf)
    runway = np.where(margin > 0, ground, np.inf)
    planes = box_planes(**HANGAR)
    hangar, hangar_decided = brute_force_entry(planes, eye, view, HANGAR["center"],
                                               np.linalg.norm(HANGAR["size"]) / 2)
    hangar = np.nan_to_num(hangar, nan=np.inf)
    # The hangar's face, by the documented numbering: the plane its entry point lies on.
    normals, offsets = unit_planes(planes)
    point = eye + np.where(np.isfinite(hangar), hangar, 0.0)[:, None] * view
    on = np.abs(point @ normals.T - offsets) <= 1e-6
    # Competed as trace_float documents, objects first: the hangar and the runway are objects
    # 0 and 1, surfaces 2 and 3 after the ground and the wall.
    lams = np.stack([hangar, runway, ground, wall])
    best = np.argmin(lams, axis=0)
    nearest = np.min(lams, axis=0)
    sky = np.isinf(nearest)
    expected_surface = np.where(sky, -1, np.array([2, 3, 0, 1])[best])
    expected_face = np.where(sky, -1, np.where(best == 0, np.argmax(on, axis=1), 0))
    # Not judged: where the hangar is grazed, met on an edge, or nearly tied with what lies
    # behind it (its foot on the ground), and the runway's edges.
    on_hangar = np.isfinite(hangar)
    decided = (hangar_decided & (np.abs(margin) > TOLERANCE_M)
               & ~(on_hangar & (best == 0) & (on.sum(axis=1) != 1))
               & ~(on_hangar & np.isclose(hangar, np.min(lams[1:], axis=0), rtol=1e-6, atol=0)))
    assert np.sum(~decided) <= 0.05 * len(view)

    frame = trace_float(scene)
    surface, face, lam = (a.reshape(-1)[decided] for a in (frame.surface, frame.face, frame.lam))
    assert np.array_equal(surface, expected_surface[decided])
    assert np.array_equal(face, expected_face[decided])
    assert np.array_equal(frame.hit.reshape(-1)[decided], ~sky[decided])
    met = ~sky[decided]
    assert np.all(np.isnan(lam[~met]))
    assert np.all(np.abs(lam[met] - nearest[decided][met]) * length[decided][met]
                  <= TOLERANCE_M * np.maximum(1.0, nearest[decided][met]))
    assert np.allclose(frame.point().reshape(-1, 3)[decided][met],
                       eye + (nearest[:, None] * view)[decided][met], rtol=0, atol=1e-6)
    # The frame shows what the rules are about: the runway winning its tie with the ground, the
    # hangar hiding the ground and the runway, two of its faces, the wall, the sky.
    assert np.sum(surface == 3) >= 20
    assert np.sum((surface == 2) & np.isfinite(runway[decided])) >= 5
    assert np.sum((surface == 2) & np.isfinite(ground[decided])) >= 20
    assert len(set(face[surface == 2])) >= 2
    assert np.sum(surface == 1) >= 20 and np.sum(surface == -1) >= 20
