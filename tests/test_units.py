"""The surface unit, nearest hit and eq. 20 unit against their golden functions."""

import numpy as np
import pytest

from golden.fixed import frame_registers, intersect, plane_unit, rotate, view_vectors
from golden.nearest import nearest
from golden.formats import Formats
from hdl.intersect import Intersect
from hdl.nearest import NearestHit
from hdl.surface import SurfaceUnit
from tests.conftest import small_scene
from tests.rtl import run_pipeline


F = Formats()


def _pixels(scene, count, rng):
    regs = frame_registers(scene, F)
    rows = rng.integers(0, scene.height_px, count)
    cols = rng.integers(0, scene.width_px, count)
    vg = rotate(F, regs.a, view_vectors(regs, rows, cols)).reshape(-1, 3)[:count]
    return regs, vg


@pytest.mark.parametrize("kind", ["plane", "horizontal"])
def test_surface_unit_matches_golden(kind):
    rng = np.random.default_rng(5)
    scene = small_scene(surfaces=[dict(kind="horizontal", height_m=-10.0),
                                  dict(kind="plane", normal=[0.3, 1.0, -0.2], d_m=20.0)],
                        pitch_deg=-4.0)
    regs, vg = _pixels(scene, 60, rng)
    # n and F are frame registers, constant through a frame: one run per surface, and for a
    # zero normal (G = 0), F = 0, and the largest |F| either way, which overflows wherever
    # |G| < 2**(offset int bits - 1 - lam_int).
    up = regs.normals[0]
    normals = [up] if kind == "horizontal" else list(regs.normals) + [(0, 0, 0)]
    offsets = [regs.offsets[0], 0, F.offset.min_int, F.offset.max_int] + \
        ([regs.offsets[1]] if kind == "plane" else [])
    runs = [(n, f) for n in normals for f in offsets]
    seen = {"meets": set(), "overflow": set()}
    for n, f in runs:
        dut = SurfaceUnit(F, kind)
        inputs = [[(dut.vg[i], int(v[i])) for i in range(3)] for v in vg]
        constants = [(dut.f, f)] + ([(dut.normal[i], n[i]) for i in range(3)]
                                    if kind == "plane" else [])
        got = run_pipeline(dut, inputs, {"q": dut.q, "meets": dut.meets,
                                         "overflow": dut.overflow, "certain": dut.certain},
                           dut.latency, constants)
        want = plane_unit(F, n, f, vg)
        assert [tuple(o.values()) for o in got] == \
            list(zip(*(w.astype(int).tolist() for w in want)))
        seen["meets"] |= set(want[1].tolist())
        seen["overflow"] |= set(want[2].tolist())
    assert seen == {"meets": {False, True}, "overflow": {False, True}}


@pytest.mark.parametrize("surfaces", [1, 2, 3, 4, 5])
def test_nearest_matches_golden(surfaces):
    rng = np.random.default_rng(50 + surfaces)
    dut = NearestHit(surfaces=surfaces, q_bits=F.lam.width)
    count = 200
    qs = rng.integers(0, 1 << F.lam.width, (surfaces, count))
    qs[:, :40] = rng.choice([0, 77, 78], (surfaces, 40))          # ties, and zero quotients
    meets = rng.random((surfaces, count)) < 0.7
    overflow = meets & (rng.random((surfaces, count)) < 0.25)
    certain = rng.random((surfaces, count)) < 0.8
    qs = np.where(meets & ~overflow, qs, 0)            # as the divider gives them
    # lambda_min: 0, 78 (the tie values either side of it) or anywhere.
    q_min = rng.choice([0, 78, 1 << (F.lam.width - 1)], count)
    q_min[100:] = rng.integers(0, 1 << F.lam.width, count - 100)

    def bits(flags, t):
        return sum(int(flags[k, t]) << k for k in range(surfaces))

    inputs = [[(dut.q[k], int(qs[k, t])) for k in range(surfaces)] +
              [(dut.meets, bits(meets, t)), (dut.overflow, bits(overflow, t)),
               (dut.certain, bits(certain, t)), (dut.q_min, int(q_min[t]))]
              for t in range(count)]
    got = run_pipeline(dut, inputs, {"q": dut.best_q, "hit": dut.hit, "oor": dut.oor,
                                     "i": dut.index}, dut.latency)
    index, met = nearest(qs, meets, overflow)
    picked = index[None].astype(np.int64)
    q = np.take_along_axis(qs, picked, axis=0)[0]
    ok = np.take_along_axis(~overflow & certain, picked, axis=0)[0] & (q >= q_min)
    for t, out in enumerate(got):
        hit = met[t] and ok[t]
        assert out == {"q": q[t] if hit else 0, "hit": hit, "oor": met[t] and not ok[t],
                       "i": index[t] if met[t] else 0}, t
    # Every kind of nearest: a quotient, a tie, an overflow, an uncertain one, none.
    assert met.any() and not met.all()
    assert (met & ok).any() and (met & ~ok).any()
    near = met & (q < q_min) & np.take_along_axis(~overflow & certain, picked, axis=0)[0]
    assert near.any() and (met & ok & (q_min > 0)).any()
    if surfaces > 1:
        tie = (qs[0] == qs[1]) & meets[0] & meets[1] & ~overflow[0] & ~overflow[1]
        assert tie.any() and (met & np.take_along_axis(overflow, picked, axis=0)[0]).any()
        assert (index > 0).any()


def test_intersect_matches_golden():
    rng = np.random.default_rng(7)
    regs, vg = _pixels(small_scene(), 100, rng)
    dut = Intersect(F)
    lams = list(rng.integers(1, 1 << F.lam.width, 100))
    lams[:2] = [(1 << F.lam.width) - 1, 1]       # the extremes of lambda
    vg = np.concatenate([vg[:98], [[F.vg.max_int // 8] * 3, [F.vg.min_int // 8] * 3]])
    hits = [t % 7 != 0 for t in range(100)]
    lams = [lam if hit else 0 for lam, hit in zip(lams, hits)]     # as NearestHit gives it
    inputs = [[(dut.lam, int(lams[t])), (dut.hit, hits[t])] +
              [(dut.vg[i], int(vg[t][i])) for i in range(3)] for t in range(100)]
    constants = [(dut.eye[i], regs.eye[i]) for i in range(3)]
    got = run_pipeline(dut, inputs, {i: dut.p[i] for i in range(3)}, dut.latency, constants)
    for t, out in enumerate(got):
        want = intersect(F, regs.eye, np.array(lams[t]), vg[t]) if hits[t] else [0, 0, 0]
        assert [out[i] for i in range(3)] == list(want)
