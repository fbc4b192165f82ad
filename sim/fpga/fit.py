"""The processor a board can hold for a scene: what a configuration needs, counted in its
RTLIL, against what the board's FPGA has, and the first configuration of a fixed order of
preference that fits.

The counts are those of the design before yosys optimizes it, so they are upper bounds:
- multipliers: the MULT18X18D instances (``hdl.multiply``) and one for each ``$mul`` cell
  (each of the colour stage's products is at most 18 x 18, which yosys maps to one block);
- block RAMs: the DP16KD instances (``hdl.rom``), and for each inferred memory the fewest
  blocks of one of the DP16KD's and PDPW16KD's shapes that hold it (yosys finds at most as
  many: 121 for the default texture where this counts 145);
- flip-flops: the widths of the ``$dff`` cells. yosys removes the constant and duplicate ones:
  of the counted, it kept 87 % on the default scene at N = 4 (20,409 of 23,398), 73 % on the
  airfield at N = 4 (56,311 of 77,158) and 70 % at N = 2 (71,598 of 102,563).

A design is held where its multipliers and block RAMs are within the FPGA's and its counted
flip-flops within :data:`FLIP_FLOP_SHARE` of the FPGA's: the airfield at N = 2, which did not
place (86 % of the flip-flops after yosys, 146 multipliers of 156), is refused, and at N = 4,
which did (67 %), is held.
"""

import json
import math
import re
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from types import SimpleNamespace

from amaranth.back import rtlil
from amaranth.hdl import Module
from amaranth.lib import wiring

from golden.shading import TEXTURE_SIZES
from hdl.colour import ColourStage
from hdl.platform import Family
from hdl.processor import CLOCKS_PER_PIXEL_LIMIT, Processor, processor_for
from hdl.view import ROTATIONS

from ..simulation.verilator_backend import design_key


__all__ = ["Resources", "CAPACITY", "CORE_LIMIT_MHZ", "PLAIN_COLOUR_MHZ", "FLIP_FLOP_SHARE",
           "Fit", "FitError", "needs", "processor_needs", "colour_needs", "fit_board"]


@dataclass(frozen=True)
class Resources:
    multipliers: int
    block_rams: int
    flip_flops: int

    def __add__(self, other):
        return Resources(self.multipliers + other.multipliers,
                         self.block_rams + other.block_rams, self.flip_flops + other.flip_flops)

    def __str__(self):
        return (f"{self.multipliers} multipliers, {self.block_rams} block RAMs, "
                f"{self.flip_flops:,} flip-flops")


#: What each ECP5 target has, as nextpnr counts it (MULT18X18D, DP16KD, TRELLIS_FF). nextpnr
#: places the 12F on the 25F's die, and so does this table.
CAPACITY = {
    "ecp5-12k": Resources(28, 56, 24_288),
    "ecp5-25k": Resources(28, 56, 24_288),
    "ecp5-45k": Resources(72, 108, 43_848),
    "ecp5-85k": Resources(156, 208, 83_640),
}

#: Where :func:`processor_needs` and :func:`colour_needs` keep their counts, by
#: :func:`design_key`.
CACHE = Path(__file__).resolve().parents[2] / "build" / "fit"

#: The fastest core clock a processor with its colour stage may have: the pipelined colour
#: stage's Fmax alone on the ECP5-85k (docs/ARCHITECTURE.md, § The colour stage). The whole
#: processor has not closed it yet: the airfield at N = 4, 100.7 MHz, does not (§ Several
#: clocks per pixel).
CORE_LIMIT_MHZ = 102.0

#: The fastest clock at which the colour stage runs unpipelined, one stage for each step: the
#: pixel domain of the 640x480@60 board build, which has it, reaches 51.3 MHz
#: (docs/board.md). Beyond it, at one clock a pixel too, the stage is pipelined, as at N > 1.
PLAIN_COLOUR_MHZ = 51.0

#: The share of the FPGA's flip-flops a design's counted flip-flops may reach.
FLIP_FLOP_SHARE = 1.0

#: The shapes (depth, width) of a block RAM for a read-only memory.
_SHAPES = ((16384, 1), (8192, 2), (4096, 4), (2048, 9), (1024, 18), (512, 36))

_CELL = re.compile(r"^\s*cell (\S+) \S+\n(.*?)^\s*end$", re.M | re.S)
_WIDTH = re.compile(r"parameter \\WIDTH (\d+)")
_MEMORY = re.compile(r"^\s*memory width (\d+) size (\d+)", re.M)


class FitError(ValueError):
    """No configuration of the processor for the scene fits the board; the message is one line
    that names what the smallest one needs, what the board has, and the board."""


def needs(design):
    """The :class:`Resources` that ``design`` (a processor, or one of its components) takes on
    ECP5, counted in its RTLIL as the module's docstring says."""
    text = rtlil.convert(design, platform=Family("ecp5"))
    multipliers = flip_flops = block_rams = 0
    for kind, body in _CELL.findall(text):
        if kind == "\\MULT18X18D" or kind == "$mul":
            multipliers += 1
        elif kind == "\\DP16KD":
            block_rams += 1
        elif kind.startswith("$") and kind.endswith("dff"):
            flip_flops += int(_WIDTH.search(body).group(1))
    for width, size in _MEMORY.findall(text):
        block_rams += min(math.ceil(int(width) / w) * math.ceil(int(size) / d)
                          for d, w in _SHAPES)
    return Resources(multipliers, block_rams, flip_flops)


class _ColourPorts(wiring.Component):
    """The colour stage's ports and latency, none of its logic: nothing to count."""

    def __init__(self, **parameters):
        self.latency = ColourStage.latency_for(**parameters)
        super().__init__(ColourStage.signature_for(**parameters))

    def elaborate(self, platform):
        return Module()


def processor_needs(config):
    """:func:`needs` of the processor of ``config``, kept in :data:`CACHE`.

    With a colour stage, the sum of two counts: the processor with :class:`_ColourPorts` in
    the stage's place, and the stage (:func:`colour_needs`), which the rotations of one
    texture share. The texture's initial words take most of a processor's conversion (4 s of
    the default scene's 6.4 s), and a fit converts up to six forms."""
    if config.texture is None:
        return _kept(design_key(config), config.build)
    described = SimpleNamespace(parameters={**config.parameters,
                                            "unit": "without its colour stage"})
    rest = _kept(design_key(described), lambda: Processor(config, colour_stage=_ColourPorts))
    return rest + colour_needs(config.colour_parameters)


def colour_needs(parameters):
    """:func:`needs` of the colour stage of ``parameters``
    (``ProcessorConfig.colour_parameters``), kept in :data:`CACHE`."""
    described = SimpleNamespace(parameters={**parameters, "unit": "colour stage"})
    return _kept(design_key(described), lambda: ColourStage(**parameters))


def _kept(key, build):
    path = CACHE / f"{key[:20]}.json"
    try:
        return Resources(**json.loads(path.read_text()))
    except (OSError, ValueError, TypeError):
        pass
    need = needs(build())
    try:
        CACHE.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(asdict(need)) + "\n")
    except OSError:
        pass
    return need


def _within(need, have):
    return (need.multipliers <= have.multipliers and need.block_rams <= have.block_rams and
            need.flip_flops <= FLIP_FLOP_SHARE * have.flip_flops)


@dataclass(frozen=True)
class Fit:
    """The processor chosen for a board.

    Members
    -------
    scene : golden.scene.Scene
        The scene as the board draws it: its texture reduced where the board's block RAMs
        cannot hold it.
    config : hdl.processor.ProcessorConfig
    needs : Resources
    notes : tuple of str
        What was changed from the scene's and the paper's forms, and why, for the report.
    """
    scene: object
    config: object
    needs: Resources
    notes: tuple


def fit_board(scene, target, *, clocks_per_pixel=None, core_limit_mhz=CORE_LIMIT_MHZ,
              progress=None):
    """The smallest processor that draws ``scene`` on the ECP5 ``target`` (a key of
    :data:`CAPACITY`), with DVI.

    The order of preference, the first that fits winning: the fewest clocks a pixel N (only
    ``clocks_per_pixel`` where given; else 1 up to the most whose core clock, N times the
    scene's pixel clock, is within ``core_limit_mhz``); the rotations in the order of
    ``hdl.view.ROTATIONS`` (the paper's canonical form first); the colour stage's blends on
    multipliers, then in the fabric. The colour stage is pipelined at N > 1, and at N = 1 for a
    pixel clock beyond :data:`PLAIN_COLOUR_MHZ`. The scene's texture is kept where the block
    RAMs hold it, else reduced to its largest mip level that they hold
    (``golden.shading.Texture.reduced``).

    ``progress(stage)`` is told each configuration tried.

    Raises
    ------
    FitError
        If none fits.
    ValueError
        If ``clocks_per_pixel`` is given and its core clock is beyond ``core_limit_mhz``, or
        ``processor_for`` refuses it; the message begins ``clocks_per_pixel = N:``.
    """
    have = CAPACITY[target]
    pixel = scene.timing.pixel_clock_mhz
    if clocks_per_pixel is not None:
        n = clocks_per_pixel
        if isinstance(n, int) and n >= 1 and n * pixel > core_limit_mhz:
            raise ValueError(f"clocks_per_pixel = {n}: {n} clocks of the {pixel:g} MHz pixel "
                             f"clock need {n * pixel:g} MHz, beyond the {core_limit_mhz:g} MHz "
                             f"that a processor with its colour stage closes "
                             f"(docs/ARCHITECTURE.md); give at most "
                             f"{max(1, int(core_limit_mhz // pixel))}")
        choices = [n]
    else:
        choices = [n for n in range(1, CLOCKS_PER_PIXEL_LIMIT + 1) if n * pixel <= core_limit_mhz]
    if not choices:
        raise FitError(f"the scene's {pixel:g} MHz pixel clock is beyond the {core_limit_mhz:g} "
                       f"MHz the processor closes on the {target}")
    forms = [(rotation, multipliers) for rotation in ROTATIONS for multipliers in (True, False)]
    tried = None
    textures = {}
    for n in choices:
        pipelined = n > 1 or n * pixel > PLAIN_COLOUR_MHZ
        # The colour stage's block RAMs differ only between its two forms.
        if pipelined not in textures:
            textures[pipelined] = _texture_for(scene, pipelined, have)
        scene_n, texture_note = textures[pipelined]
        measured = {}

        def measure(form):
            if form not in measured:
                rotation, multipliers = form
                if progress is not None:
                    progress(f"fitting N = {n}, {rotation} rotation, blends "
                             f"{'on multipliers' if multipliers else 'in the fabric'}")
                config = processor_for(scene_n, video="dvi", clocks_per_pixel=n,
                                       rotation=rotation, colour_multipliers=multipliers,
                                       colour_pipelined=pipelined)
                measured[form] = config, processor_needs(config)
            return measured[form]

        # The last form is the smallest: where it does not fit, no form at this N does.
        _, need = measure(forms[-1])
        if tried is None or need.flip_flops < tried[1].flip_flops:
            tried = (n, need)
        if not _within(need, have):
            continue
        for rotation, multipliers in forms:
            config, need = measure((rotation, multipliers))
            if _within(need, have):
                break
        notes = [texture_note] if texture_note else []
        if rotation != ROTATIONS[0]:
            _, canonical = measure((ROTATIONS[0], forms[0][1]))
            short = f"the {have.multipliers} multipliers" \
                if canonical.multipliers > have.multipliers else \
                f"the {have.flip_flops:,} flip-flops counted" \
                if canonical.flip_flops > have.flip_flops else f"the {have.block_rams} block RAMs"
            notes.append(f"the {rotation} rotation, bit for bit the canonical one: the "
                         f"canonical form needs more than {short}")
        if not multipliers:
            notes.append("the colour stage's blends in the fabric, bit for bit the same: the "
                         "multipliers go to the geometry")
        if n > 1 and not config.taps:
            notes.append(f"the isotropic filter: the forms with the anisotropic filter need "
                         f"more than the board has, and the {rotation} rotation, which has no "
                         f"registers of A for its footprint, has none")
        if pipelined and n == 1:
            notes.append(f"the colour stage pipelined, bit for bit the same: the "
                         f"{pixel:g} MHz pixel clock is beyond the {PLAIN_COLOUR_MHZ:g} MHz of "
                         f"its one-stage form")
        return Fit(scene_n, config, need, tuple(notes))
    n, need = tried
    raise FitError(f"the scene needs {need} at best (N = {n}); the board's {target} has "
                   f"{have.multipliers} multipliers, {have.block_rams} block RAMs and "
                   f"{have.flip_flops:,} flip-flops")


def _texture_for(scene, pipelined, have):
    """``scene`` with the largest of its texture's levels whose colour stage, ``pipelined`` or
    not, fits ``have``'s block RAMs, and a note where that is not the texture itself."""
    texture = scene.shading.texture if scene.shading is not None else None
    if texture is None:
        return scene, None
    for size in sorted((s for s in TEXTURE_SIZES if s <= texture.size), reverse=True):
        smaller = texture.reduced(size)
        if smaller is None:
            break
        candidate = replace(scene, shading=replace(scene.shading, texture=smaller))
        colour = processor_for(candidate, colour_pipelined=pipelined).colour_parameters
        rams = colour_needs(colour).block_rams
        if rams <= have.block_rams:
            if size == texture.size:
                return scene, None
            return candidate, (f"the texture reduced from {texture.size}x{texture.size} to "
                               f"{size}x{size} texels of {smaller.texel_m:g} m, its level "
                               f"{texture.size_bits - smaller.size_bits}: the full one needs "
                               f"more than the {have.block_rams} block RAMs")
    return scene, None
