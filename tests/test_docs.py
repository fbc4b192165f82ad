"""docs/ARCHITECTURE.md stays true to the code."""

import re
from pathlib import Path

from hdl.processor import ProcessorConfig


DOC = Path(__file__).parent.parent / "docs" / "ARCHITECTURE.md"


def _pipeline_rows():
    text = DOC.read_text().split("## The pipeline", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in text.splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        if len(cells) == 5 and re.fullmatch(r"\d+( → \d+)?", cells[0]):
            rows.append(cells)
    return rows, text


def test_stage_table_matches_processor():
    processor = ProcessorConfig()
    rows, text = _pipeline_rows()
    per_unit = {}
    for stages, unit, _, _, latency in rows:
        first, *last = (int(s) for s in stages.split(" → "))
        assert int(latency) == (last[0] - first if last else 0), stages
        per_unit[unit] = per_unit.get(unit, 0) + int(latency)
    per_unit.pop("raster")
    assert per_unit == {name: latency for name, _, latency in processor.stages()}
    # Stages follow on: each row starts where the previous one ended.
    ends = [int(r[0].split(" → ")[-1]) for r in rows]
    starts = [int(r[0].split(" → ")[0]) for r in rows]
    assert starts[1:] == ends[:-1]
    assert f"**total latency** | | **{processor.latency}**" in text


def test_sphere_table_matches_the_unit():
    from golden.formats import Formats
    from hdl.sphere import SphereUnit
    text = DOC.read_text().split("## The sphere unit", 1)[1].split("\n## ", 1)[0]
    ends = [int(m) for m in re.findall(r"^\| \d+ → (\d+) \|", text, re.M)]
    assert ends[-1] == SphereUnit.latency_for(Formats())
    assert f"latency is {SphereUnit.latency_for(Formats())} cycles" in text


def test_forms_table_latencies_match():
    text = DOC.read_text().split("## Specialized forms", 1)[1]
    for form, kwargs in (("canonical", {}), ('`rotation="first_column"`',
                                             dict(rotation="first_column")),
                         ('`rotation="incremental"`', dict(rotation="incremental"))):
        row = next(line for line in text.splitlines() if line.startswith(f"| {form} |"))
        assert row.rstrip(" |").endswith(f"| {ProcessorConfig(**kwargs).latency}"), row


def test_formats_table_matches_formats():
    from golden.formats import Formats
    fm = Formats()
    text = DOC.read_text().split("## Formats", 1)[1].split("\n## ", 1)[0]
    expected = {"A's entries, normals n": fm.coef, "V_v, U_3, V_0, W_0, pitch": fm.view,
                "V_g = A·V_v": fm.vg, "G = n·V_g": fm.g, "r_h = r0 + A·h": fm.pos,
                "F = d - n·r_h": fm.offset, "lambda": fm.lam, "P = r_h + lambda·V_g": fm.point,
                "sphere: w = -u": fm.u, "sphere: s = w·V_g": fm.s, "sphere: k": fm.k,
                "sphere: \\|V_g\\|^2": fm.v2, "sphere: disc = s^2 - k\\|V_g\\|^2": fm.disc,
                "sphere: G = s + floor(sqrt(disc))": fm.sphere_g}
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        if len(cells) == 5 and cells[0] in expected:
            rows[cells[0]] = (cells[1], cells[2])
    assert rows == {name: (str(f), str(f.width)) for name, f in expected.items()}


def test_readme_latencies_match():
    text = (DOC.parent.parent / "README.md").read_text()
    assert f"One pixel per clock, {ProcessorConfig().latency} cycles from the raster" in text
    assert f"with one, the latency is {ProcessorConfig(spheres=1).latency} cycles" in text


def test_pending_bank_size_matches():
    size = ProcessorConfig().register_map.layout.size
    assert re.search(rf"copy of the registers: {size} flip-flops for the canonical form with "
                     rf"K = 2", DOC.read_text())


def test_colour_table_matches_the_stage():
    from golden.artwork import default_texture_image
    from golden.shading import Texture
    from hdl.colour import ColourStage
    section = DOC.read_text().split("## The colour stage", 1)[1].split("\n## ", 1)[0]
    text, anisotropic = section.split("### The anisotropic filter")
    tables = []
    for part in (text, anisotropic):
        rows = re.findall(r"^\| (\d+) → (\d+) \|.*\| (\d+) \|$", part, re.M)
        assert [int(a) for a, _, _ in rows[1:]] == [int(b) for _, b, _ in rows[:-1]]
        assert all(int(b) - int(a) == int(n) for a, b, n in rows)
        tables.append(rows)
    processor = ProcessorConfig(texture=Texture(default_texture_image(4), 0))
    latency = ColourStage.latency_for(processor.formats, processor.texture)
    assert int(tables[0][-1][1]) == latency
    assert f"its latency is {latency} cycles, the processor's {processor.latency} with it" \
        in text
    # With taps: the numbered rows to the blends, then M for the mean and 6 for the shading.
    filtered = int(tables[1][-1][1])
    assert f"| {filtered} → {filtered} + M |" in anisotropic
    assert f"| {filtered} + M → {filtered + 6} + M |" in anisotropic
    latencies = [ColourStage.latency_for(processor.formats, processor.texture, pipelined=True,
                                         taps=m, clocks=m) for m in (2, 4, 8)]
    assert latencies == [filtered + 6 + m for m in (2, 4, 8)]
    assert f"latency is {filtered + 6} + M cycles: {latencies[0]} at M = 2, {latencies[1]} at " \
        f"4, {latencies[2]} at 8" in " ".join(anisotropic.split())


def test_airfield_latencies_match():
    from golden.scene import load_scene
    from hdl.processor import processor_for
    airfield = load_scene(DOC.parent.parent / "scenes" / "airfield.toml")
    to_p, coloured = (processor_for(airfield, colour=c).latency for c in (False, True))
    readme = " ".join((DOC.parent.parent / "README.md").read_text().split())
    assert f"the pipeline is {to_p} cycles long to the point P, and {coloured} with the colour " \
        f"stage" in readme
    objects = " ".join((DOC.parent / "objects.md").read_text().split())
    assert f"has a latency of {to_p} cycles to P against the canonical " \
        f"{ProcessorConfig().latency}, and {coloured} with the colour stage" in objects


def test_register_tables_spell_the_register_map():
    # Each table's names, as the register map spells them with the documents' placeholders.
    from hdl.regs import RegisterMap as R
    objects = (DOC.parent / "objects.md").read_text()
    for name in (R.slab_normal("{j}", "{s}", "0..2"), R.f_hi("{j}", "{s}"),
                 R.f_lo("{j}", "{s}"), R.closed("{j}")):
        assert re.search(rf"^\| [^|]*`{re.escape(name)}`", objects, re.M), name
    colour = (DOC.parent / "colour.md").read_text()
    for name in (R.face_rgb("{j}", "{f}"), *R.COLOUR):
        assert re.search(rf"^\| [^|]*`{re.escape(name)}`", colour, re.M), name


def test_several_clocks_table_matches_processor():
    processor = ProcessorConfig(clocks_per_pixel=3)
    text = DOC.read_text().split("## Several clocks per pixel", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and re.fullmatch(r"\d+ → \d+", cells[0]):
            first, last = (int(s) for s in cells[0].split(" → "))
            assert int(cells[3]) == last - first, cells
            rows.append((cells[1], first, last - first))
    assert rows == processor.stages()
    assert f"**total latency** | | **{processor.latency}**" in text
    assert len(processor.lanes) == 1


def test_the_board_simulation_table_matches_its_constants():
    from hdl.board.serializer import LATENCY
    from sim.simulation.board import LOCK_CYCLES, RESET_EDGES
    text = DOC.read_text().split("## The board's top level in simulation", 1)[1]
    text = text.split("\n## ", 1)[0]
    first_edge = LOCK_CYCLES + RESET_EDGES + 1
    assert f"in the middle of core clock period {LOCK_CYCLES} (`LOCK_CYCLES`)" in text
    assert f"after {RESET_EDGES} more core clock edges (`RESET_EDGES`)" in text
    assert f"it ends at core edge {first_edge} |" in text
    assert f"takes the symbol of golden cycle m·N − {first_edge} |" in text
    assert f"{LATENCY} bit clock periods later" in text
    assert f"sample 10m + {2 * LATENCY} |" in text
