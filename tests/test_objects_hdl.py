"""The object unit and the nearest hit with objects against their golden functions."""

import numpy as np
import pytest

from golden.fixed import ObjectSlab, object_slabs, object_unit
from golden.nearest import nearest
from golden.formats import Formats
from golden.objects import Slab, Solid, box
from hdl.nearest import NearestHit
from hdl.solid import ObjectUnit
from tests.rtl import run_pipeline


F = Formats()


def _unit(v):
    return v / np.linalg.norm(v)


def _object(rng, count, horizontal):
    """A random object of ``count`` slabs seen from the origin, and view vectors V_g aimed at
    points about it: a box (slabs 0-2, the horizontal first) and random one-sided slabs
    tangent to a sphere inside it; with ``horizontal`` False, slab 0 is tilted too."""
    centre = rng.uniform(-40, 40, 3) + np.array([0.0, 0.0, 80.0])
    size = rng.uniform(2, 30, 3)
    yaw = rng.uniform(-180, 180)
    slabs = list(box(centre, size, yaw).slabs)[:count]
    if not horizontal:
        tilt = _unit(rng.normal(size=3))
        slabs[0] = Slab(tuple(tilt), d_hi=float(tilt @ centre + size[1] / 2),
                        d_lo=float(tilt @ centre - size[1] / 2))
    while len(slabs) < count:
        n = _unit(rng.normal(size=3))
        slabs.append(Slab(tuple(n), d_hi=float(n @ centre + rng.uniform(1, 10))))
    obj = Solid("solid", tuple(slabs), ())
    regs = object_slabs(obj, np.zeros(3), F)
    # Open a face now and then, where the unit must ignore it.
    regs = tuple(ObjectSlab(r.normal, r.f_hi, r.f_lo, r.hi and rng.random() < 0.9,
                            r.lo and rng.random() < 0.9, r.horizontal) for r in regs)
    targets = centre + rng.uniform(-0.7, 0.7, (160, 3)) * np.max(size)
    directions = targets / np.linalg.norm(targets, axis=1)[:, None] * rng.uniform(0.05, 4, 160)[:, None]
    vg = np.round(directions * (1 << F.vg_frac)).astype(np.int64)
    vg[::9, 1] = 0                      # parallel to the horizontal slab
    vg[::13] = -vg[::13]                # away from the object
    vg[::17] //= 1 << 14                # short vectors: large quotients, overflows
    return regs, vg


@pytest.mark.parametrize("slabs, horizontal, seed", [(1, False, 1), (2, False, 2), (3, True, 3),
                                                      (5, False, 4)])
def test_object_unit_matches_golden(slabs, horizontal, seed):
    rng = np.random.default_rng(seed)
    dut = ObjectUnit(F, slabs, horizontal)
    seen = {"met": set(), "overflow": set(), "face": set()}
    for _ in range(3):
        regs, vg = _object(rng, slabs, horizontal)
        constants = []
        for j, slab in enumerate(regs):
            constants += [(dut.f_hi[j], slab.f_hi), (dut.f_lo[j], slab.f_lo)]
            constants += [(dut.normal[j][i], slab.normal[i]) for i in range(3)]
        constants.append((dut.closed, sum((slab.hi << (2 * j)) | (slab.lo << (2 * j + 1))
                                          for j, slab in enumerate(regs))))
        inputs = [[(dut.vg[i], int(v[i])) for i in range(3)] for v in vg]
        got = run_pipeline(dut, inputs, {"q": dut.q, "meets": dut.meets,
                                         "overflow": dut.overflow, "certain": dut.certain,
                                         "face": dut.face}, dut.latency, constants)
        want = object_unit(F, regs, vg)
        assert [tuple(o.values()) for o in got] == \
            list(zip(*(np.asarray(w).astype(int).tolist() for w in want)))
        seen["met"] |= set(want[1].tolist())
        seen["overflow"] |= set(want[2].tolist())
        seen["face"] |= set(want[4][want[1]].tolist())
    # (One slab seen from outside it is always entered by the same face.)
    assert seen["met"] == {False, True} and (slabs == 1 or len(seen["face"]) > 1), seen


def test_nearest_puts_objects_first_and_names_them():
    rng = np.random.default_rng(9)
    surfaces, objects, face_bits = 2, 3, 3
    units = surfaces + objects
    dut = NearestHit(surfaces=surfaces, q_bits=F.lam.width, objects=objects,
                     face_bits=face_bits)
    count = 200
    qs = rng.choice([0, 5, 77, 78], (units, count))         # ties everywhere
    meets = rng.random((units, count)) < 0.6
    overflow = meets & (rng.random((units, count)) < 0.15)
    qs = np.where(meets & ~overflow, qs, 0)
    faces = np.where(np.arange(units)[:, None] >= surfaces,
                     rng.integers(0, 1 << face_bits, (units, count)), 0)
    faces = np.where(meets, faces, 0)

    def bits(flags, t):
        return sum(int(flags[k, t]) << k for k in range(units))

    inputs = [[(dut.q[k], int(qs[k, t])) for k in range(units)] +
              [(dut.face[k], int(faces[k, t])) for k in range(units)] +
              [(dut.meets, bits(meets, t)), (dut.overflow, bits(overflow, t)),
               (dut.certain, (1 << units) - 1), (dut.q_min, 1)]
              for t in range(count)]
    got = run_pipeline(dut, inputs, {"index": dut.index, "object": dut.object,
                                     "face": dut.best_face, "q": dut.best_q}, dut.latency)
    index, met = nearest(qs, meets, overflow, order=[2, 3, 4, 0, 1])
    won_by_object = 0
    for t, out in enumerate(got):
        k = int(index[t])
        if not met[t]:
            assert out == {"index": 0, "object": 0, "face": 0, "q": 0}
            continue
        is_object = k >= surfaces
        won_by_object += is_object and meets[:surfaces, t].any() and \
            qs[k, t] == qs[:surfaces, t][meets[:surfaces, t]].min()
        assert out["index"] == (0 if is_object else k), t
        assert out["object"] == (k - surfaces + 1 if is_object else 0), t
        assert out["face"] == faces[k, t], t
    # Objects won ties with surfaces.
    assert won_by_object > 5


def test_objects_on_the_spherical_earth_match_golden():
    # A sphere unit (81 cycles) beside object units (53): the shorter ones wait for it.
    import tomllib
    from golden.scene import DEFAULT_SCENE_TOML, parse_scene, resized
    from hdl.processor import processor_for
    from sim.simulation import simulate
    from tests.conftest import blanking
    doc = resized(tomllib.loads(DEFAULT_SCENE_TOML), 24, 16, **blanking(24))
    doc["aircraft"].update(position_m=[0.0, 40.0, 0.0], yaw_deg=0.0, pitch_deg=-5.0,
                           roll_deg=0.0)
    doc["surface"] = [dict(kind="sphere", radius_m=6371000.0)]
    doc["object"] = [dict(kind="box", center_m=[400.0, 10.0, 0.0], size_m=[30.0, 40.0, 60.0],
                          yaw_deg=25.0),
                     dict(kind="facet", vertices_m=[[100.0, 0.0, -30.0], [2000.0, 0.0, -30.0],
                                                    [2000.0, 0.0, 30.0], [100.0, 0.0, 30.0]])]
    scene = parse_scene(doc)
    processor = processor_for(scene)
    assert processor.parameters["spheres"] == 1
    result = simulate(processor, [scene], backend="amaranth")
    assert result.report["mismatches"] == 0, result.report["first_mismatches"]
    # The earth, the box and the runway are all in view.
    assert set(np.unique(result.frames[0].surface)) == {-1, 0, 1, 2}
