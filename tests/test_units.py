"""The surface unit, nearest hit and eq. 20 unit against their golden functions."""

import numpy as np
import pytest

from golden.fixed import divide, dot_normal, frame_registers, intersect, nearest, rotate, \
    view_vectors
from golden.formats import Formats
from hdl.intersect import Intersect
from hdl.nearest import NearestHit
from hdl.surface import SurfaceUnit
from tests.conftest import small_scene
from tests.rtl import run_pipeline


F = Formats()
RNG = np.random.default_rng(5)


def _pixels(scene, count):
    regs = frame_registers(scene, F)
    rows = RNG.integers(0, scene.height_px, count)
    cols = RNG.integers(0, scene.width_px, count)
    vg = rotate(F, regs.a, view_vectors(regs, rows, cols)).reshape(-1, 3)[:count]
    return regs, vg


def test_surface_unit_matches_golden():
    scene = small_scene(surfaces=[dict(kind="plane", normal=[0.3, 1.0, -0.2], d_m=20.0),
                                  dict(kind="horizontal", height_m=-10.0)],
                        pitch_deg=-4.0)
    regs, vg = _pixels(scene, 60)
    # n and F are frame registers, constant through a frame: one run per surface, and one
    # each for a zero normal (G = 0) and F = 0.
    hits = total = 0
    for n, f in list(zip(regs.normals, regs.offsets)) + [((0, 0, 0), regs.offsets[0]),
                                                         (regs.normals[0], 0)]:
        dut = SurfaceUnit(F)
        inputs = [[(dut.vg[i], int(v[i])) for i in range(3)] for v in vg]
        constants = [(dut.normal[i], n[i]) for i in range(3)] + [(dut.f, f)]
        got = run_pipeline(dut, inputs, {"q": dut.q, "hit": dut.hit}, dut.latency, constants)
        q, hit = divide(F, f, dot_normal(F, n, vg))
        assert [(o["q"], o["hit"]) for o in got] == list(zip(q.tolist(), hit.astype(int)))
        hits += int(hit.sum())
        total += len(vg)
    assert 0 < hits < total


@pytest.mark.parametrize("surfaces", [1, 2, 3])
def test_nearest_matches_golden(surfaces):
    dut = NearestHit(surfaces, F.lam.width)
    count = 200
    lams = RNG.integers(0, 1 << F.lam.width, (surfaces, count))
    lams[:, :20] = 77                            # ties
    hits = RNG.random((surfaces, count)) < 0.6
    inputs = [[(dut.q[k], int(lams[k, t])) for k in range(surfaces)] +
              [(dut.hits, sum(int(hits[k, t]) << k for k in range(surfaces)))]
              for t in range(count)]
    got = run_pipeline(dut, inputs, {"q": dut.best_q, "hit": dut.best_hit, "i": dut.index},
                       dut.latency)
    want_q, want_hit, want_i = nearest(np.where(hits, lams, 0), hits)
    for t, out in enumerate(got):
        assert out["hit"] == want_hit[t]
        if want_hit[t]:
            assert (out["q"], out["i"]) == (want_q[t], want_i[t])


def test_intersect_matches_golden():
    regs, vg = _pixels(small_scene(), 100)
    dut = Intersect(F)
    lams = list(RNG.integers(1, 1 << F.lam.width, 100))
    lams[:2] = [(1 << F.lam.width) - 1, 1]       # the extremes of lambda
    vg = np.concatenate([vg[:98], [[F.vg.max_int // 8] * 3, [F.vg.min_int // 8] * 3]])
    hits = [t % 7 != 0 for t in range(100)]
    inputs = [[(dut.lam, int(lams[t])), (dut.hit, hits[t])] +
              [(dut.vg[i], int(vg[t][i])) for i in range(3)] for t in range(100)]
    constants = [(dut.eye[i], regs.eye[i]) for i in range(3)]
    got = run_pipeline(dut, inputs, {i: dut.p[i] for i in range(3)}, dut.latency, constants)
    for t, out in enumerate(got):
        want = intersect(F, regs.eye, np.array(lams[t]), vg[t]) if hits[t] else [0, 0, 0]
        assert [out[i] for i in range(3)] == list(want)
