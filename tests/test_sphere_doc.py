import math
import re
from pathlib import Path

import pytest

from sim.reports.sphere_doc import Case, hardware_table, iteration_table, main


DOC = Path(__file__).parent.parent / "docs" / "sphere.md"
ITERATIONS = (1, 2, 4, 8)


def _rows(table):
    """{(case index, measure): [cells of the K columns and the closed form]}."""
    rows, case = {}, -1
    for line in table.splitlines()[2:]:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        if cells[0]:
            case += 1
        rows[case, cells[2]] = cells[3:]
    return rows


def _reach(cell):
    return {"all": math.inf, "none": 0.0}[cell] if cell in ("all", "none") else float(cell)


@pytest.fixture(scope="module")
def small_table():
    return iteration_table(cases=(Case(1000.0), Case(12000.0)), iterations=ITERATIONS,
                           width=64, height=48)


def test_table_shape(small_table):
    header = small_table.splitlines()[0]
    assert header.endswith("| K = 1 | K = 2 | K = 4 | K = 8 | closed form |")
    rows = _rows(small_table)
    assert {measure for _, measure in rows} == {
        "screen: reach", "old: reach", "hit pixels left without a point",
        "sky pixels given a point"}
    assert all(len(cells) == len(ITERATIONS) + 1 for cells in rows.values())


def test_more_iterations_reach_at_least_as_far(small_table):
    rows = _rows(small_table)
    for (case, measure), cells in rows.items():
        if not measure.endswith("reach"):
            continue
        reach = [_reach(c) for c in cells[:-1]]
        assert reach == sorted(reach), (case, measure, cells)
        # One step is not enough at 1/8 of a footprint, and the closed form reaches the horizon.
        assert reach[0] < math.inf and cells[-1] == "all", (case, measure, cells)


def test_over_the_tangent_point_no_hit_is_lost(small_table):
    rows = _rows(small_table)
    for (case, measure), cells in rows.items():
        if measure == "hit pixels left without a point":
            assert set(cells) == {"0"}
        if measure == "sky pixels given a point":
            sky = [int(c.replace(",", "")) for c in cells[:-1]]
            assert sky == sorted(sky, reverse=True) and cells[-1] == "0"


def test_docs_are_current(tmp_path, capsys):
    out = tmp_path / "sphere.md"
    assert main(["--out", str(out)]) == 0
    assert DOC.read_text() == out.read_text(), \
        "docs/sphere.md is stale; run python -m sim.reports.sphere_doc --out docs/sphere.md"


def test_hardware_table_keeps_the_rule_to_the_horizon():
    table = hardware_table(cases=(Case(5.0), Case(12000.0), Case(100.0, 60000.0, True)),
                           width=64, height=48)
    lines = table.splitlines()
    assert lines[0].startswith("| eye | horizon | exact hits | hits | out of range |")
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        reach, kept = cells[6], cells[-1]
        assert kept == "yes" and (reach == "all" or float(reach) >= 0.95), line
        # Nothing is answered beyond the horizon, and the farthest hit is near it.
        assert 0.5 < float(cells[5]) < 1.0, line
