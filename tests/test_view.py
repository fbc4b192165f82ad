"""The view-vector unit and the rotation against golden.fixed.view_vectors and rotate."""

import numpy as np
import pytest
from golden.fixed import frame_registers, rotate, view_vectors
from golden.formats import Formats
from hdl.dot import DotProduct
from hdl.regs import RegisterMap
from hdl.shapes import shape_of
from hdl.view import ROTATIONS, ViewUnit, ViewVector
from sim.host import register_values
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


@pytest.mark.parametrize("rotation", ROTATIONS)
def test_view_unit_matches_golden(rotation):
    """Every form of V_g = A·V_v, over whole small frames in real attitudes, blanking included
    (only active pixels are compared: outside them the incremental sums may wrap)."""
    regmap = RegisterMap(F, ("plane",), 12, rotation)
    width, height, h_total, v_total = 12, 6, 15, 8
    positions = [(r, c) for r in range(v_total) for c in range(h_total)]
    for scene in (small_scene(width=width, height=height, h_blank=3, v_blank=2),
                  small_scene(width=width, height=height, h_blank=3, v_blank=2,
                              yaw_deg=-150.0, pitch_deg=80.0, roll_deg=-170.0)):
        regs = frame_registers(scene, F)
        dut = ViewUnit(regmap)
        values = register_values(regmap, regs, scene.timing)
        constants = [(dut.regs[name], values[name]) for name, _ in regmap.fields]
        # Two frames, so the second starts from the accumulators' end-of-frame state.
        inputs = [[(dut.first_col, c == 0), (dut.first_row, r == 0)]
                  for _ in range(2) for r, c in positions]
        got = run_pipeline(dut, inputs, {i: dut.vg[i] for i in range(3)}, dut.latency,
                           constants)
        want = rotate(F, regs.a, view_vectors(regs, np.arange(height), np.arange(width)))
        for (r, c), out in zip(positions * 2, got):
            if r < height and c < width:
                assert [out[i] for i in range(3)] == want[r, c].tolist(), (r, c)


def test_dot_product_matches_golden_rotation():
    """The dot product at the extremes of its operands, against golden.fixed.rotate."""
    dut = DotProduct(terms=3, a_shape=shape_of(F.coef), b_shape=shape_of(F.view),
                     y_shape=shape_of(F.vg), shift=F.vg_shift)
    lo, hi = F.view.min_int, F.view.max_int
    one = 1 << F.coef_frac
    rng = np.random.default_rng(4)
    # Rows of permutations of ±1 (orthonormal, so V_g stays in range) and of a real attitude,
    # against the extremes of V_v and random vectors.
    # (|V_v| < 8 holds for real view vectors, so the extremes go with the permutations only.)
    permutations = [(one, 0, 0), (0, -one, 0), (0, 0, one)]
    attitude = frame_registers(small_scene(yaw_deg=33.0, roll_deg=-12.0), F).a
    rows = permutations + [tuple(attitude[3 * i:3 * i + 3]) for i in range(3)]
    extremes = [(hi, lo + 1, hi), (lo, -1, 1), (hi, hi, hi)]
    randoms = [tuple(int(x) for x in rng.integers(lo // 2, hi // 2, 3)) for _ in range(20)]
    cases = [(a, v) for a in permutations for v in extremes] + \
        [(a, v) for a in rows for v in randoms]
    inputs = [[(dut.a[i], a[i]) for i in range(3)] + [(dut.b[i], v[i]) for i in range(3)]
              for a, v in cases]
    got = run_pipeline(dut, inputs, {"y": dut.y}, dut.latency)
    for (a, v), out in zip(cases, got):
        want = rotate(F, a + (0,) * 6, np.array(v, dtype=np.int64))[0]
        assert F.vg.min_int <= want <= F.vg.max_int, "the case itself must be in range"
        assert out["y"] == want, (a, v)
