"""[[object]] tables: a bad one is refused with one SceneError naming the field, the value and what
is allowed; a good one gives the slabs worked out by hand."""

import copy
import math
import re
import tomllib

import numpy as np
import pytest

from golden.objects import OBJECT_LIMIT, SHARPEST_DEG, SLAB_LIMIT
from golden.scene import DEFAULT_SCENE_TOML, SceneError, load_scene, parse_scene


@pytest.fixture
def doc():
    return copy.deepcopy(tomllib.loads(DEFAULT_SCENE_TOML))


def parse_with(doc, *objects):
    doc["object"] = list(objects)
    return parse_scene(doc)


def box(**fields):
    return {"kind": "box", "center_m": [200.0, 5.0, 0.0], "size_m": [10.0, 10.0, 10.0], **fields}


def solid(planes, **fields):
    return {"kind": "solid", "planes": planes, **fields}


def facet(vertices, **fields):
    return {"kind": "facet", "vertices_m": vertices, **fields}


CUBE = [[1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 1], [0, -1, 0, 1], [0, 0, 1, 1], [0, 0, -1, 1]]
SQUARE = [[0, 0, 0], [10, 0, 0], [10, 0, 10], [0, 0, 10]]
NAN = float("nan")

CENTER = "must be 3 finite numbers in metres, each within ±65536"
SIZE = "must be 3 extents in metres, each at most 65536"
YAW = "must be a finite number of degrees in [-360, 360]"
PLANE_LIST = ("must be a list of planes [n_x, n_y, n_z, d_m], each the half-space n·r <= d_m, "
              "finite numbers with |d_m|/|n| within ±65536")
PLANES = f"{PLANE_LIST}, at most 16"
FLAT = ("the solid is flat: it must be at least 0.01 m thick in every direction (a facet draws "
        "a flat polygon)")
#: (x, z) of eight directions around the vertical.
RING = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)]
VERTICES = "must be a list of 3 to 7 vertices, each 3 finite numbers in metres within ±65536"
SHARP = "it is as sharp as an edge of {}, and the least allowed is 1°"


def wedge(run):
    """A wedge on the ground along z, |z| <= 1: y >= 0, run·y <= x and x <= 100; its edge on the
    z axis is atan(1/run) sharp."""
    return [[0, -1, 0, 0], [-1, run, 0, 0], [1, 0, 0, 100], [0, 0, 1, 1], [0, 0, -1, 1]]


def sliver(half):
    """A triangle on the ground from the origin to x = 100, ``half`` wide either side there:
    2·atan(half/100) sharp at vertex 0."""
    return [[0, 0, 0], [100, 0, half], [100, 0, -half]]


def with_a_square_end(theta):
    """The sharpness of a corner where an edge of ``theta`` radians ends on a face at right
    angles to both its faces, as the angle of an edge (docs/objects.md): the hull of the three
    normals is nearest the origin at h = sin(theta/2)/sqrt(1 + sin(theta/2)^2), in degrees."""
    half = math.sin(theta / 2)
    return math.degrees(2 * math.asin(half / math.sqrt(1 + half * half)))


def refusal(objects, message):
    return pytest.param(objects, message, id=message.split(" ")[0].rstrip(":"))


def planes_refusal(planes, why):
    return refusal([solid(planes)], f"object[0].planes = {planes!r}: {why}")


def vertices_refusal(vertices, why):
    return refusal([facet(vertices)], f"object[0].vertices_m = {vertices!r}: {why}")


BAD = [
    refusal([dict(kind="cone")], "object[0].kind = 'cone': must be one of 'box', 'solid', 'facet'"),
    refusal([box(), dict(kind="sphere")],
            "object[1].kind = 'sphere': must be one of 'box', 'solid', 'facet'"),
    refusal([dict(center_m=[0.0, 0.0, 0.0])],
            "object[0].kind is missing: must be one of 'box', 'solid', 'facet'"),
    refusal([dict(kind="box", center_m=[200.0, 5.0, 0.0])], f"object[0].size_m is missing: {SIZE}"),
    refusal([dict(kind="solid")], f"object[0].planes is missing: {PLANE_LIST}"),
    refusal([dict(kind="facet")], f"object[0].vertices_m is missing: {VERTICES}"),
    # Mistyped: a string, a bool, a short list, where a list of numbers belongs.
    refusal([box(center_m="here")], f"object[0].center_m = 'here': {CENTER}"),
    refusal([box(size_m="10")], f"object[0].size_m = '10': {SIZE}"),
    refusal([box(size_m=[True, 10.0, 10.0])], f"object[0].size_m = [True, 10.0, 10.0]: {SIZE}"),
    refusal([box(yaw_deg="30")], f"object[0].yaw_deg = '30': {YAW}"),
    refusal([box(yaw_deg=400)], f"object[0].yaw_deg = 400: {YAW}"),
    refusal([solid("cube")], f"object[0].planes = 'cube': {PLANES}"),
    refusal([solid(CUBE[:5] + [[0, 0, -1]])], f"object[0].planes = {CUBE[:5] + [[0, 0, -1]]!r}: "
                                              f"{PLANES}"),
    refusal([solid(CUBE * 3)], f"object[0].planes = {CUBE * 3!r}: {PLANES}"),
    refusal([facet("square")], f"object[0].vertices_m = 'square': {VERTICES}"),
    refusal([facet([[0, 0], [10, 0], [0, 10]])],
            f"object[0].vertices_m = [[0, 0], [10, 0], [0, 10]]: {VERTICES}"),
    # NaN, wherever a number goes.
    refusal([box(center_m=[NAN, 5.0, 0.0])], f"object[0].center_m = [nan, 5.0, 0.0]: {CENTER}"),
    refusal([box(size_m=[10.0, NAN, 10.0])], f"object[0].size_m = [10.0, nan, 10.0]: {SIZE}"),
    refusal([box(yaw_deg=NAN)], f"object[0].yaw_deg = nan: {YAW}"),
    refusal([solid(CUBE[:5] + [[0, 0, -1, NAN]])],
            f"object[0].planes = {CUBE[:5] + [[0, 0, -1, NAN]]!r}: {PLANES}"),
    refusal([facet([[0, 0, 0], [10, 0, 0], [0, 0, NAN]])],
            f"object[0].vertices_m = [[0, 0, 0], [10, 0, 0], [0, 0, nan]]: {VERTICES}"),
    # A box: every extent at least 1 cm, every corner within the position limit.
    refusal([box(size_m=[10.0, 0.0, 10.0])],
            "object[0].size_m = [10.0, 0.0, 10.0]: must be 3 extents of at least 0.01 m, not 0.0 "
            "in y"),
    refusal([box(size_m=[-1.0, 10.0, 10.0])],
            "object[0].size_m = [-1.0, 10.0, 10.0]: must be 3 extents of at least 0.01 m, not "
            "-1.0 in x"),
    refusal([box(size_m=[10.0, 10.0, 0.005])],
            "object[0].size_m = [10.0, 10.0, 0.005]: must be 3 extents of at least 0.01 m, not "
            "0.005 in z"),
    # 65535 + 10/2; yawed 45 degrees, 65530 + 10 cos 45°.
    refusal([box(center_m=[65535.0, 5.0, 0.0])],
            "object[0].center_m = [65535.0, 5.0, 0.0]: a corner of the box is 65540 m from the "
            "origin along an axis; every corner must lie within ±65536 m"),
    refusal([box(center_m=[65530.0, 5.0, 0.0], yaw_deg=45.0)],
            "object[0].center_m = [65530.0, 5.0, 0.0]: a corner of the box is 65537.1 m from the "
            "origin along an axis; every corner must lie within ±65536 m"),
    refusal([facet([[70000, 0, 0], [70010, 0, 0], [70000, 0, 10]])],
            f"object[0].vertices_m = [[70000, 0, 0], [70010, 0, 0], [70000, 0, 10]]: {VERTICES}"),
    # A solid: every plane within the position limit (|d|/|n|, a plane it does not need too),
    # every corner too, bounded, not empty, not flat.
    refusal([solid([[1, 0, 0, 70000], [-1, 0, 0, -69990]] + CUBE[2:])],
            "object[0].planes[0] = [1, 0, 0, 70000]: the plane is 70000 m from the origin; it "
            "must be within 65536 m"),
    refusal([solid(CUBE + [[1, 0, 0, 300000]])],
            "object[0].planes[6] = [1, 0, 0, 300000]: the plane is 300000 m from the origin; it "
            "must be within 65536 m"),
    # 350000 / |(3, 4, 0)|; 131073 / 2; -140000 / 2.
    refusal([solid(CUBE + [[3, 4, 0, 350000]])],
            "object[0].planes[6] = [3, 4, 0, 350000]: the plane is 70000 m from the origin; it "
            "must be within 65536 m"),
    refusal([solid(CUBE + [[2, 0, 0, 131073]])],
            "object[0].planes[6] = [2, 0, 0, 131073]: the plane is 65536.5 m from the origin; it "
            "must be within 65536 m"),
    refusal([solid([[0, 0, -2, -140000]] + CUBE)],
            "object[0].planes[0] = [0, 0, -2, -140000]: the plane is 70000 m from the origin; it "
            "must be within 65536 m"),
    # Every plane within 65536 m (x + y <= 90000 is 63640 m away), the corner (90000, 0, ±1)
    # not.
    planes_refusal([[1, 1, 0, 90000], [0, -1, 0, 0], [-1, 0, 0, 0], [0, 0, 1, 1], [0, 0, -1, 1]],
                   "a corner of the solid is 90000 m from the origin along an axis; every corner "
                   "must lie within ±65536 m"),
    refusal([solid(CUBE + [[0, 0, 0, 1]])],
            "object[0].planes[6] = [0, 0, 0, 1]: the normal is zero; a plane [n_x, n_y, n_z, d_m] "
            "needs a normal n that is not zero"),
    refusal([solid([[0, 0, 0, -3]] + CUBE)],
            "object[0].planes[0] = [0, 0, 0, -3]: the normal is zero; a plane [n_x, n_y, n_z, "
            "d_m] needs a normal n that is not zero"),
    planes_refusal(CUBE[:3], "3 planes: a bounded solid needs at least 4"),
    planes_refusal(CUBE[:5] + [[0, 0, -1, -2]],
                   "the solid is empty: no point keeps every half-space"),
    # Flat: no thickness at all; 9 mm thick in y; 9 mm thick along (3, 4, 0)/5, 0.045 / 5.
    planes_refusal(CUBE[:5] + [[0, 0, -1, -1]], FLAT),
    planes_refusal(CUBE[:2] + [[0, 1, 0, 0.009], [0, -1, 0, 0]] + CUBE[4:], FLAT),
    planes_refusal(CUBE[:2] + [[3, 4, 0, 0], [-3, -4, 0, 0.045]] + CUBE[4:], FLAT),
    # Nine slabs: a base and eight sides, no two opposite.
    planes_refusal([[0, -1, 0, 0]] + [[x, 1, z, 1] for x, z in RING],
                   "9 slabs (pairs of opposite faces, or single faces): an object has at most 8"),
    # A facet: 3 to 7 vertices, no two within 1 cm, of a plane convex polygon.
    vertices_refusal(SQUARE[:2], "2 vertices: a facet has 3 to 7"),
    vertices_refusal([[k, 0, k * k] for k in range(8)], "8 vertices: a facet has 3 to 7"),
    vertices_refusal([[0, 0, 0], [10, 0, 0], [10, 0, 0], [0, 0, 10]],
                     "vertices 1 and 2 are 0 m apart; they must be at least 0.01 m apart"),
    vertices_refusal(SQUARE + [[0, 0, 0]],
                     "vertices 0 and 4 are 0 m apart; they must be at least 0.01 m apart"),
    # Not neighbours: the polygon goes out and comes back to where it started.
    vertices_refusal([[0, 0, 0], [10, 0, 0], [0, 0, 0], [0, 0, 10]],
                     "vertices 0 and 2 are 0 m apart; they must be at least 0.01 m apart"),
    # |(0.003, 0, 0.004)| = 0.005.
    vertices_refusal([[0, 0, 0], [10, 0, 0], [0.003, 0, 0.004], [0, 0, 10]],
                     "vertices 0 and 2 are 0.005 m apart; they must be at least 0.01 m apart"),
    vertices_refusal([[0, 0, 0], [10, 0, 0], [20, 0, 0]],
                     "the vertices are in a line: a facet encloses an area"),
    # A skew quadrilateral: its mean plane is y = 0.005, each vertex 5 mm off it.
    vertices_refusal([[0, 0, 0], [10, 0.01, 0], [10, 0, 10], [0, 0.01, 10]],
                     "the vertices are not coplanar: vertex 0 is 0.005 m from their mean "
                     "plane; the most allowed is 0.001 m"),
    vertices_refusal([[0, 0, 0], [10, 0, 0], [2, 0, 2], [0, 0, 10]],
                     "the polygon is not convex: its edges must all turn the same way, with no "
                     "three vertices in a line"),
    vertices_refusal([[0, 0, 0], [5, 0, 0], [10, 0, 0], [10, 0, 10], [0, 0, 10]],
                     "the polygon is not convex: its edges must all turn the same way, with no "
                     "three vertices in a line"),
    # Sharp: the wedge's edge of atan(1/200) = 0.2865°, which ends square on z <= 1 in a corner
    # of 0.2865° (with_a_square_end), the first of two alike; a needle 1000 m tall on a base
    # 14 m square, its side faces 90° apart but its apex 2·atan(0.007) = 0.802° sharp; a
    # triangle 2·atan(0.5/100) = 0.573° sharp at vertex 0, its plane square to its edges.
    planes_refusal(wedge(200), "the solid is too sharp: where planes 0, 1 and 3 meet "
                               + SHARP.format("0.286°")),
    planes_refusal([[0, -1, 0, 0], [1, 0.007, 0, 1007], [-1, 0.007, 0, -993], [0, 0.007, 1, 7],
                    [0, 0.007, -1, 7]],
                   "the solid is too sharp: where planes 1, 2, 3 and 4 meet "
                   + SHARP.format("0.802°")),
    vertices_refusal(sliver(0.5), "the facet is too sharp: at vertex 0 " + SHARP.format("0.573°")),
    # Unknown fields, in each kind.
    refusal([box(colour="red")], "object[0].colour = 'red': unknown field; object[0] has "
                                 "center_m, kind, size_m, yaw_deg"),
    refusal([solid(CUBE, size_m=[1, 1, 1])],
            "object[0].size_m = [1, 1, 1]: unknown field; object[0] has kind, planes"),
    refusal([facet(SQUARE, yaw_deg=0)],
            "object[0].yaw_deg = 0: unknown field; object[0] has kind, vertices_m"),
    refusal([box()] * (OBJECT_LIMIT + 1),
            f"object: {OBJECT_LIMIT + 1} [[object]] tables: a scene has at most {OBJECT_LIMIT}, "
            f"each drawn by an object unit of its own"),
    refusal([5], "object[0] = 5: must be a table"),
]


@pytest.mark.parametrize("objects, message", BAD)
def test_bad_object_is_refused(doc, objects, message):
    with pytest.raises(SceneError, match=f"^{re.escape(message)}$"):
        parse_with(doc, *objects)


def test_an_object_table_not_an_array_is_refused(doc):
    # `[object]` where `[[object]]` was meant.
    doc["object"] = box()
    message = f"object = {box()!r}: must be [[object]] tables"
    with pytest.raises(SceneError, match=f"^{re.escape(message)}$"):
        parse_scene(doc)


@pytest.mark.parametrize("planes", [
    # A square column, open along z.
    [[1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 1], [0, -1, 0, 1]],
    # A cube without its z >= -1 face: the sixth plane, x + y + z <= 5, closes nothing.
    CUBE[:5] + [[1, 1, 1, 5]],
    # A roof with no floor: every normal points up.
    [[1, 1, 0, 1], [-1, 1, 0, 1], [0, 1, 1, 1], [0, 1, -1, 1]],
])
def test_unbounded_solid_is_refused_along_a_direction_it_runs_to_infinity(doc, planes):
    with pytest.raises(SceneError) as refused:
        parse_with(doc, solid(planes))
    message = str(refused.value)
    found = re.fullmatch(rf"object\[0\]\.planes = {re.escape(repr(planes))}: the solid is "
                         rf"unbounded: it runs to infinity along \[(.*)\]", message)
    assert found, message
    direction = np.array([float(x) for x in found.group(1).split(",")])
    # The direction is printed to 4 decimals.
    assert np.linalg.norm(direction) == pytest.approx(1.0, abs=1e-3)
    assert all(np.dot(p[:3], direction) <= 1e-3 for p in planes)


def eye_doc(doc):
    """The aircraft level, heading along x: the eye exactly at (0.5, 301, -0.25)."""
    doc["aircraft"].update(position_m=[0.0, 300.0, 0.0], yaw_deg=0.0, pitch_deg=0.0,
                           roll_deg=0.0)
    doc["eye"]["offset_m"] = [0.5, 1.0, -0.25]
    return doc


@pytest.mark.parametrize("center, where", [
    # Nearest face, the top at y = 305: 301 - 305.
    ([0.0, 300.0, 0.0], "inside this box (4 m inside its nearest face)"),
    ([0.0, 296.0005, 0.0], "inside this box (0.0005 m inside its nearest face)"),
    # The top at y = 301, through the eye.
    ([0.0, 296.0, 0.0], "on this box (0 m outside its nearest face)"),
    ([0.0, 295.9995, 0.0], "on this box (0.0005 m outside its nearest face)"),
])
def test_eye_inside_or_on_an_object_is_refused(doc, center, where):
    message = (f"object[1]: the eye, at [0.5, 301.0, -0.25] m, is {where}; it must be at least "
               f"0.001 m outside it")
    with pytest.raises(SceneError, match=f"^{re.escape(message)}$"):
        parse_with(eye_doc(doc), box(), box(center_m=center))
    # 1.5 mm below the eye is clear of it.
    parse_with(eye_doc(doc), box(center_m=[0.0, 295.9985, 0.0]))


def test_eye_on_a_facet_is_refused(doc):
    message = ("object[0]: the eye, at [0.5, 301.0, -0.25] m, is on this facet (0 m outside its "
               "nearest face); it must be at least 0.001 m outside it")
    with pytest.raises(SceneError, match=f"^{re.escape(message)}$"):
        parse_with(eye_doc(doc), facet([[0, 301, -5], [5, 301, -5], [5, 301, 5], [0, 301, 5]]))


def test_load_scene_names_the_file(tmp_path):
    path = tmp_path / "hangar.toml"
    path.write_text(DEFAULT_SCENE_TOML + '\n[[object]]\nkind = "box"\n'
                    'center_m = [200.0, 5.0, 0.0]\nsize_m = [10.0, 0.0, 10.0]\n')
    message = (f"{path}: object[0].size_m = [10.0, 0.0, 10.0]: must be 3 extents of at least "
               f"0.01 m, not 0.0 in y")
    with pytest.raises(SceneError, match=f"^{re.escape(message)}$"):
        load_scene(path)


def faces(slab):
    """The closed faces of a slab as (outward unit normal, d), the solid on outward·r <= d."""
    n = np.array(slab.normal)
    return [(tuple(s * n), s * d) for s, d in ((1, slab.d_hi), (-1, slab.d_lo)) if d is not None]


def assert_faces(slabs, expected):
    got = sorted((tuple(np.round(n, 12) + 0.0), round(d, 9)) for s in slabs for n, d in faces(s))
    assert got == sorted((tuple(np.round(n, 12) + 0.0), round(d, 9)) for n, d in expected)


def test_box_is_three_slabs_the_horizontal_first(doc):
    obj, = parse_with(doc, box(center_m=[200.0, 5.0, 30.0], size_m=[10.0, 4.0, 20.0])).objects
    assert obj.kind == "box"
    assert [(s.normal, s.d_hi, s.d_lo) for s in obj.slabs] == [
        ((0.0, 1.0, 0.0), 7.0, 3.0), ((1.0, 0.0, 0.0), 205.0, 195.0),
        ((0.0, 0.0, 1.0), 40.0, 20.0)]
    assert obj.slabs[0].horizontal
    assert sorted(map(tuple, obj.vertices)) == [(x, y, z) for x in (195, 205) for y in (3, 7)
                                                for z in (20, 40)]


def test_yawed_box_turns_its_x_and_z_faces(doc):
    # Yaw 90 degrees turns x to -z and z to x: x' = (0, 0, -1), x'·c = -30; z' = (1, 0, 0).
    obj, = parse_with(doc, box(center_m=[200.0, 5.0, 30.0], size_m=[10.0, 4.0, 20.0],
                               yaw_deg=90.0)).objects
    top, across, along = obj.slabs
    assert (top.normal, top.d_hi, top.d_lo) == ((0.0, 1.0, 0.0), 7.0, 3.0)
    assert across.normal == pytest.approx((0.0, 0.0, -1.0), abs=1e-15)
    assert (across.d_hi, across.d_lo) == pytest.approx((-25.0, -35.0))
    assert along.normal == pytest.approx((1.0, 0.0, 0.0), abs=1e-15)
    assert (along.d_hi, along.d_lo) == pytest.approx((210.0, 190.0))


def test_rectangle_facet_is_its_plane_and_two_edge_slabs(doc):
    # A runway on the ground, 1900 m by 40 m.
    runway = [[100, 0, -20], [2000, 0, -20], [2000, 0, 20], [100, 0, 20]]
    obj, = parse_with(doc, facet(runway)).objects
    plane, *edges = obj.slabs
    assert obj.kind == "facet" and len(obj.slabs) == 3
    assert (plane.normal, plane.d_hi, plane.d_lo) == ((0.0, 1.0, 0.0), 0.0, 0.0)
    assert all(s.d_hi is not None and s.d_lo is not None for s in edges)
    assert_faces(edges, [((0, 0, -1), 20), ((0, 0, 1), 20), ((-1, 0, 0), -100), ((1, 0, 0), 2000)])
    assert np.array_equal(obj.vertices, runway)


def test_tilted_triangle_facet_has_an_upward_normal(doc):
    # In the plane x + y = 10, listed either way round: the normal (1, 1, 0)/sqrt(2) is upward.
    triangle = [[10, 0, 0], [0, 10, 0], [5, 5, 10]]
    for vertices in (triangle, triangle[::-1]):
        obj, = parse_with(doc, facet(vertices)).objects
        plane = obj.slabs[0]
        assert plane.normal == pytest.approx((0.5 ** 0.5, 0.5 ** 0.5, 0.0))
        assert plane.d_hi == plane.d_lo == pytest.approx(10 / 2 ** 0.5)
        assert len(obj.slabs) == 4                  # no two edges are parallel


def test_pyramid_base_is_the_lower_face_of_a_horizontal_first_slab(doc):
    # Apex (0, 1, 0) over the square |x|, |z| <= 1 on the ground; the normals of any length.
    # The base, -2y <= 0, has no partner and looks straight down: it is y >= 0, the open-topped
    # slab of (0, 1, 0), and goes first; the sides keep their order, each n·r <= d.
    planes = [[0, -2, 0, 0], [1, 1, 0, 1], [-1, 1, 0, 1], [0, 3, 3, 3], [0, 1, -1, 1]]
    obj, = parse_with(doc, solid(planes)).objects
    assert obj.kind == "solid"
    base, *sides = obj.slabs
    assert (base.normal, base.d_hi, base.d_lo) == ((0.0, 1.0, 0.0), None, 0.0)
    assert base.horizontal
    h = 0.5 ** 0.5
    assert [s.d_lo for s in sides] == [None] * 4
    assert [s.normal for s in sides] == [pytest.approx(n, abs=1e-15) for n in
                                         [(h, h, 0.0), (-h, h, 0.0), (0.0, h, h), (0.0, h, -h)]]
    assert [s.d_hi for s in sides] == pytest.approx([h] * 4, abs=1e-15)
    assert sorted(np.round(obj.vertices, 12).tolist()) == \
        [[-1, 0, -1], [-1, 0, 1], [0, 1, 0], [1, 0, -1], [1, 0, 1]]


def test_frustum_pairs_its_top_and_base_into_the_first_slab(doc):
    # The pyramid cut at y = 0.5: the top, listed before the base, pairs with it, and that
    # horizontal slab moves first.
    planes = [[1, 1, 0, 1], [-1, 1, 0, 1], [0, 1, 1, 1], [0, 1, -1, 1], [0, 1, 0, 0.5],
              [0, -1, 0, 0]]
    obj, = parse_with(doc, solid(planes)).objects
    first, *sides = obj.slabs
    assert (first.normal, first.d_hi, first.d_lo) == ((0.0, 1.0, 0.0), 0.5, 0.0)
    assert len(sides) == 4 and all(s.d_lo is None for s in sides)
    assert len(obj.vertices) == 8


def test_as_many_objects_as_the_limit(doc):
    scene = parse_with(doc, *[box(center_m=[200.0, 5.0, 20.0 * j]) for j in range(OBJECT_LIMIT)])
    assert len(scene.objects) == OBJECT_LIMIT
    assert parse_scene(tomllib.loads(DEFAULT_SCENE_TOML)).objects == ()


def test_wall_listed_top_edge_first_has_a_horizontal_first_slab(doc):
    # A wall in the plane z = 0, 10 m long and 5 m high: its top and bottom edges pair into the
    # slab 0 <= y <= 5, which goes before the facet's plane.
    obj, = parse_with(doc, facet([[0, 5, 0], [10, 5, 0], [10, 0, 0], [0, 0, 0]])).objects
    assert [(s.normal, s.d_hi, s.d_lo) for s in obj.slabs] == [
        ((0.0, 1.0, 0.0), 5.0, 0.0), ((0.0, 0.0, 1.0), 0.0, 0.0), ((1.0, 0.0, 0.0), 10.0, 0.0)]


@pytest.mark.parametrize("planes", [
    # 11 mm thick in y; 11 mm along (3, 4, 0)/5, 0.055 / 5.
    CUBE[:2] + [[0, 1, 0, 0.011], [0, -1, 0, 0]] + CUBE[4:],
    CUBE[:2] + [[3, 4, 0, 0], [-3, -4, 0, 0.055]] + CUBE[4:],
])
def test_solid_a_little_over_a_centimetre_thick_is_accepted(doc, planes):
    obj, = parse_with(doc, solid(planes)).objects
    assert len(obj.slabs) == 3 and len(obj.vertices) == 8


def test_plane_at_the_position_limit_is_accepted(doc):
    # 2x <= 131072 is x <= 65536: it closes nothing, and is a slab of its own.
    obj, = parse_with(doc, solid(CUBE + [[2, 0, 0, 131072]])).objects
    assert len(obj.slabs) == 4
    assert (obj.slabs[3].normal, obj.slabs[3].d_hi, obj.slabs[3].d_lo) == \
        ((1.0, 0.0, 0.0), 65536.0, None)


@pytest.mark.parametrize("scale", [1e-320, 1e-200, 1e200, 1e300])
@pytest.mark.filterwarnings("error")
def test_plane_normal_of_any_magnitude_is_normalized(doc, scale):
    # The cube, its x <= 1 face and a cut x + y <= 1 written at ``scale``: the squares of the
    # normal's components would underflow or overflow.
    h = 0.5 ** 0.5
    obj, = parse_with(doc, solid([[scale, 0, 0, scale]] + CUBE[1:]
                                 + [[scale, scale, 0, scale]])).objects
    assert_faces(obj.slabs, [(tuple(p[:3]), p[3]) for p in CUBE] + [((h, h, 0), h)])


def test_facet_of_seven_vertices_fills_the_slab_limit(doc):
    # On the ground, its edges (5, 0), (3, 4), (-2, 4), (-5, 1), (-3, -3), (0, -1), (2, -5) in
    # (x, z), no two parallel: the plane and one slab per edge.
    polygon = [(0, 0), (5, 0), (8, 4), (6, 8), (1, 9), (-2, 6), (-2, 5)]
    obj, = parse_with(doc, facet([[x, 0, z] for x, z in polygon])).objects
    assert len(obj.slabs) == 8 == SLAB_LIMIT
    assert (obj.slabs[0].normal, obj.slabs[0].d_hi, obj.slabs[0].d_lo) == \
        ((0.0, 1.0, 0.0), 0.0, 0.0)
    assert all(s.d_hi is not None and s.d_lo is None for s in obj.slabs[1:])


def test_triangle_with_a_one_centimetre_edge_is_accepted(doc):
    # 10 cm tall: 2·atan(0.005/0.1) = 5.7° at its apex, clear of the sharpness limit.
    obj, = parse_with(doc, facet([[0, 0, 0], [0.01, 0, 0], [0.005, 0, 0.1]])).objects
    assert obj.kind == "facet" and len(obj.slabs) == 4


@pytest.mark.parametrize("run", [50, 57, 58, 60])
def test_wedge_is_refused_exactly_when_sharper_than_the_limit(doc, run):
    # Corners of 1.146°, 1.005°, 0.988° and 0.955°, worked out by hand.
    corner = with_a_square_end(math.atan(1 / run))
    if corner >= SHARPEST_DEG:
        obj, = parse_with(doc, solid(wedge(run))).objects
        assert len(obj.vertices) == 6
        return
    message = (f"object[0].planes = {wedge(run)!r}: the solid is too sharp: where planes 0, 1 "
               f"and 3 meet {SHARP.format(f'{corner:.3g}°')}")
    with pytest.raises(SceneError, match=f"^{re.escape(message)}$"):
        parse_with(doc, solid(wedge(run)))


@pytest.mark.parametrize("half", [1.0, 0.88, 0.87, 0.8])
def test_sliver_facet_is_refused_exactly_when_sharper_than_the_limit(doc, half):
    # 1.146°, 1.008°, 0.997° and 0.917° at vertex 0: its edges' faces meet there at the
    # polygon's angle, and its plane is square to both.
    corner = with_a_square_end(2 * math.atan(half / 100))
    if corner >= SHARPEST_DEG:
        obj, = parse_with(doc, facet(sliver(half))).objects
        assert len(obj.slabs) == 4
        return
    message = (f"object[0].vertices_m = {sliver(half)!r}: the facet is too sharp: at vertex 0 "
               f"{SHARP.format(f'{corner:.3g}°')}")
    with pytest.raises(SceneError, match=f"^{re.escape(message)}$"):
        parse_with(doc, facet(sliver(half)))


@pytest.mark.parametrize("table, first", [
    # The cube, its y >= -1 face listed before its y <= 1 face: the slab -1 <= y <= 1.
    (solid([[0, -1, 0, 1], [0, 1, 0, 1], [1, 0, 0, 1], [-1, 0, 0, 1], [0, 0, 1, 1],
            [0, 0, -1, 1]]), ((0.0, 1.0, 0.0), 1.0, -1.0)),
    # The wall above, listed from its bottom edge: the slab 0 <= y <= 5.
    (facet([[0, 0, 0], [10, 0, 0], [10, 5, 0], [0, 5, 0]]), ((0.0, 1.0, 0.0), 5.0, 0.0)),
])
def test_listed_bottom_face_first_has_a_horizontal_first_slab(doc, table, first):
    obj, = parse_with(doc, table).objects
    assert (obj.slabs[0].normal, obj.slabs[0].d_hi, obj.slabs[0].d_lo) == first


def test_rod_thinner_than_a_centimetre_across_is_refused(doc):
    # A hexagonal rod along x, 2 m long: its cross-section has corners (y, z) = (±0.0045,
    # ±0.0005) and (0, ±0.006), 9 mm across in y and 12 mm in z, but less spread in z
    # (variance 1.22e-5 m² against 1.35e-5 m² in y).
    planes = [[1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 0.0045], [0, -1, 0, 0.0045],
              [0, 11, 9, 0.054], [0, -11, 9, 0.054], [0, 11, -9, 0.054], [0, -11, -9, 0.054]]
    message = f"object[0].planes = {planes!r}: {FLAT}"
    with pytest.raises(SceneError, match=f"^{re.escape(message)}$"):
        parse_with(doc, solid(planes))
