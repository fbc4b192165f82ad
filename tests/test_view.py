"""The view-vector unit and the rotation against golden.fixed.view_vectors and rotate."""

import numpy as np
from golden.fixed import frame_registers, rotate, view_vectors
from golden.formats import Formats
from hdl.view import Rotation, ViewVector
from tests.conftest import small_scene
from tests.rtl import run_pipeline


F = Formats()


def test_view_vector_steps_through_the_raster():
    regs = frame_registers(small_scene(width=5, height=3, h_blank=2, v_blank=1), F)
    dut = ViewVector(F)
    h_total, v_total = 7, 4
    positions = [(r, c) for _ in range(2) for r in range(v_total) for c in range(h_total)]
    inputs = [[(dut.first_col, c == 0), (dut.first_row, r == 0)] for r, c in positions]
    constants = list(zip((dut.u3, dut.v0, dut.w0, dut.pitch), regs.view))
    got = run_pipeline(dut, inputs, {i: dut.vv[i] for i in range(3)}, dut.latency, constants)
    want = view_vectors(regs, np.arange(v_total), np.arange(h_total))
    for (r, c), out in zip(positions, got):
        assert [out[i] for i in range(3)] == want[r, c].tolist(), (r, c)


def test_rotation_matches_golden():
    rng = np.random.default_rng(4)
    dut = Rotation(F)
    # Real attitudes and view vectors over the whole range, plus the format's extremes.
    cases = []
    for scene in (small_scene(), small_scene(yaw_deg=-150.0, pitch_deg=80.0, roll_deg=-170.0)):
        regs = frame_registers(scene, F)
        vv = view_vectors(regs, rng.integers(0, scene.height_px, 20),
                          rng.integers(0, scene.width_px, 20)).reshape(-1, 3)
        cases += [(regs.a, v) for v in vv[:40]]
    lo, hi = F.view.min_int, F.view.max_int
    one = 1 << F.coef_frac
    # The extremes of V_v through permutations of ±1 (orthonormal, so V_g stays in range).
    cases += [((one, 0, 0, 0, one, 0, 0, 0, one), (hi, lo, hi)),
              ((0, 0, -one, -one, 0, 0, 0, one, 0), (hi, hi, hi)),
              ((0, one, 0, 0, 0, one, one, 0, 0), (lo, -1, 1))]
    inputs = []
    for a, v in cases:
        step = [(dut.a[i], a[i]) for i in range(9)] + [(dut.vv[i], int(v[i])) for i in range(3)]
        inputs.append(step)
    got = run_pipeline(dut, inputs, {i: dut.vg[i] for i in range(3)}, dut.latency)
    for (a, v), out in zip(cases, got):
        want = rotate(F, a, np.array(v, dtype=np.int64))
        assert [out[i] for i in range(3)] == want.tolist()
