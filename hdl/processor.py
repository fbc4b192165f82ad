"""The special processor: one ray per pixel, one pixel per clock or one every N clocks.

A :class:`ProcessorConfig` describes a processor, its register map, latency and ports, without
building any hardware; :func:`processor_for` chooses the one for a scene; and
:class:`Processor` is the hardware a configuration describes.
"""

from dataclasses import dataclass

from amaranth.hdl import Array, C, Module, Signal
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from golden.footprint import A_REGISTERS
from golden.formats import Formats
from golden.objects import OBJECT_LIMIT, SLAB_LIMIT
from golden.scene import SURFACE_LIMIT
from golden.shading import Texture
from golden.tmds import LANES, SYMBOL_BITS

from .colour import ColourStage
from .delay import Delay
from .footprint import STEP_LAYOUT
from .intersect import Intersect
from .nearest import NearestHit
from .raster import Raster, RasterTag
from .regs import RegisterFile, RegisterMap
from .shapes import shape_of
from .solid import ObjectUnit
from .sphere import SphereUnit
from .surface import ANSWER, SurfaceUnit, answer_members
from .tmds import DVIEncoder, TMDSEncoder
from .view import ROTATIONS, ViewUnit


__all__ = ["ProcessorConfig", "Processor", "processor_for", "output_layout", "face_bits",
           "Lane", "CLOCKS_PER_PIXEL_LIMIT"]


#: The most clocks per pixel a processor takes.
CLOCKS_PER_PIXEL_LIMIT = 8


@dataclass(frozen=True)
class Lane:
    """One unit of the hardware and the faces it serves, one a clock: ``kind`` is a surface
    unit's (``"sphere"``, ``"horizontal"``, ``"plane"``) or ``"object"``, ``slabs`` an object
    unit's slabs (0 for a surface unit), ``units`` the indices, among the nearest hit's
    inputs (the surface units', then the object units'), of the units it serves, in the
    order of its clocks."""
    kind: str
    slabs: int
    units: tuple


def face_bits(slabs):
    """The width of the output's face: the widest object unit's, ``slabs`` holding each unit's
    slabs; one bit without objects."""
    return max((ObjectUnit.face_bits(s) for s in slabs), default=1)


def output_layout(formats, surfaces, slabs=(), colour=False, video=False):
    """The processor's per-cycle output: the raster's sync signals and the pixel's result,
    its colour (red, green, blue) with a colour stage, and the three TMDS lanes' symbols with
    a DVI output."""
    return data.StructLayout({
        "tag": RasterTag,
        "hit": 1,
        "oor": 1,
        "surface": NearestHit.index_bits(surfaces),
        "object": NearestHit.object_bits(len(slabs)),
        "face": face_bits(slabs),
        "lam": shape_of(formats.lam),
        "p": data.ArrayLayout(shape_of(formats.point), 3),
        **({"rgb": data.ArrayLayout(8, 3)} if colour else {}),
        **({"tmds": data.ArrayLayout(SYMBOL_BITS, LANES)} if video else {}),
    })


class ProcessorConfig:
    """A processor's parameters, and everything that follows from them without building it: its
    register map, its stages and latency, and its ports.

    Each pixel is a hit (``hit``), out of range (``oor``: a surface is met but the accuracy
    rule cannot be guaranteed, or lambda is beyond its range) or sky (neither); see
    ``golden.fixed``. Units of different latencies (a sphere unit is longer than a plane unit)
    are aligned by delaying the shorter ones' results.

    Every pixel leaves ``latency`` cycles after the raster reaches it, with its sync signals
    delayed alike; the pipeline never stalls. At N clocks per pixel the raster shows each pixel
    for N clocks and the output holds its result for as many (``golden.frames``); each unit
    of the hardware, a :class:`Lane`, serves up to N of the units the register map describes,
    one a clock, and their answers are gathered for the nearest hit on the pixel's last clock. The register bank swaps at each frame boundary, so
    the timing must leave the pipeline at least ``latency`` cycles of blanking after the last
    active pixel to drain; the host checks it.

    Two configurations with equal parameters describe the same hardware, and compare equal.

    Parameters
    ----------
    formats : golden.formats.Formats
    surfaces : int
        K, the number of surface units (default 2).
    counter_bits : int
        Width of the raster counters (default 12: totals of up to 4095 columns and lines).
    rotation : str
        The form of V_g = A·V_v, one of ``hdl.view.ROTATIONS`` (default ``"canonical"``).
    spheres : int
        How many of the K surface units, the first ones, are sphere units
        (``hdl.sphere.SphereUnit``; default 0).
    horizontal : int
        How many of the units after the spheres are specialized to horizontal planes
        (G = V_y, eq. 13); the others draw any plane (``hdl.surface.SurfaceUnit``; default 0).
    objects : int
        Object units (``hdl.solid.ObjectUnit``), convex solids and facets; their indices follow
        the surface units', and they win a tie with a surface (default 0).
    slabs : int or tuple of int
        Slabs (pairs of opposite faces) of each object unit, or one count for all
        (default 3, a box).
    object_horizontal : bool
        Slab 0 of every object unit is horizontal, G = V_y without multipliers, as a box's
        top and bottom and a runway's plane are (default False).
    texture : golden.shading.Texture or None
        With a texture, a colour stage (``hdl.colour.ColourStage``) after eq. 20 gives every
        pixel its colour, ``out.rgb``, and the other fields wait for it (default None).
    video : None or "dvi"
        With ``"dvi"`` (and a texture), ``out.tmds`` holds the three TMDS lanes' symbols
        (``hdl.tmds.DVIEncoder``, lane 0 blue with the sync pulses at the polarity of the
        ``sync_high`` register): the encoding of the output ``video_latency`` cycles
        earlier; nothing else waits for it (default None).
    clocks_per_pixel : int
        N, 1 to ``CLOCKS_PER_PIXEL_LIMIT``: the clocks the processor spends on each pixel
        (default 1, the paper's form, a unit for every surface and object).
    colour_multipliers : bool
        The colour stage's blends on the FPGA's multipliers (default True), or else in the
        fabric, for an FPGA whose multipliers the geometry needs (``hdl.colour.Lerp``).
    colour_pipelined : bool or None
        The colour stage pipelined (``hdl.colour.ColourStage``): more stages, each shorter, and
        each texture bank's address registered beside its block RAMs, for a clock beyond the
        one-stage form's. None (the default) pipelines it at N > 1 only.
    reset_registers : dict or None
        Every frame register's value at reset, by name (``RegisterMap.checked_values``): the
        set in force from reset, which the raster draws from its first frame without a
        write (default None: zeros, a blank frame; see ``golden.frames``).
    taps : int or None
        M, the colour stage's anisotropic taps a pixel (``hdl.colour.ColourStage``): 0, the
        isotropic filter, or a power of two from 2 to N, one tap a clock. None (the default)
        takes the largest power of two up to N, and 0 at N = 1, without a texture, or with
        the ``"incremental"`` rotation, which has no registers of A for the footprint.

    Raises
    ------
    ValueError
        If a parameter is out of its range.
    """

    def __init__(self, formats=None, surfaces=2, counter_bits=12, rotation="canonical",
                 horizontal=0, spheres=0, objects=0, slabs=3, object_horizontal=False,
                 texture=None, video=None, clocks_per_pixel=1, colour_multipliers=True,
                 colour_pipelined=None, reset_registers=None, taps=None):
        formats = Formats() if formats is None else formats
        if not isinstance(surfaces, int) or surfaces < 1:
            raise ValueError(f"the number of surface units must be a positive integer, "
                             f"not {surfaces!r}")
        if not isinstance(counter_bits, int) or not 2 <= counter_bits <= 16:
            raise ValueError(f"counter_bits must be an integer in [2, 16], not {counter_bits!r}")
        if rotation not in ROTATIONS:
            raise ValueError(f"rotation must be one of {', '.join(ROTATIONS)}, not {rotation!r}")
        if not isinstance(spheres, int) or not 0 <= spheres <= surfaces:
            raise ValueError(f"sphere units must be an integer in [0, {surfaces}], "
                             f"not {spheres!r}")
        if not isinstance(horizontal, int) or not 0 <= horizontal <= surfaces - spheres:
            raise ValueError(f"horizontal units must be an integer in [0, {surfaces - spheres}], "
                             f"not {horizontal!r}")
        if not isinstance(objects, int) or objects < 0:
            raise ValueError(f"object units must be a non-negative integer, not {objects!r}")
        slabs = (slabs,) * objects if isinstance(slabs, int) else tuple(slabs)
        if len(slabs) != objects or any(not isinstance(n, int) or n < 1 for n in slabs):
            raise ValueError(f"slabs must be a positive integer, or one for each of the "
                             f"{objects} object units, not {slabs!r}")
        if not isinstance(object_horizontal, bool):
            raise ValueError(f"object_horizontal must be True or False, "
                             f"not {object_horizontal!r}")
        if texture is not None and not isinstance(texture, Texture):
            raise ValueError(f"texture must be a golden.shading.Texture or None, "
                             f"not {texture!r}")
        if video not in (None, "dvi"):
            raise ValueError(f"video must be None or 'dvi', not {video!r}")
        if video is not None and texture is None:
            raise ValueError("a DVI output needs the colour stage: give a texture")
        if not isinstance(clocks_per_pixel, int) or \
                not 1 <= clocks_per_pixel <= CLOCKS_PER_PIXEL_LIMIT:
            raise ValueError(f"clocks_per_pixel must be an integer in "
                             f"[1, {CLOCKS_PER_PIXEL_LIMIT}], not {clocks_per_pixel!r}")
        if not isinstance(colour_multipliers, bool):
            raise ValueError(f"colour_multipliers must be True or False, "
                             f"not {colour_multipliers!r}")
        if colour_pipelined is None:
            colour_pipelined = clocks_per_pixel > 1
        if not isinstance(colour_pipelined, bool):
            raise ValueError(f"colour_pipelined must be True, False or None, "
                             f"not {colour_pipelined!r}")
        if taps is None:
            taps = 1 << (clocks_per_pixel.bit_length() - 1) if clocks_per_pixel > 1 and \
                texture is not None and rotation != "incremental" else 0
        if not isinstance(taps, int) or isinstance(taps, bool) or taps < 0 or \
                taps & (taps - 1) or taps == 1 or taps > clocks_per_pixel:
            raise ValueError(f"taps must be 0 (the isotropic filter) or a power of two from 2 "
                             f"to clocks_per_pixel, {clocks_per_pixel}, not {taps!r}")
        if taps and texture is None:
            raise ValueError("the anisotropic filter's taps need the colour stage: give a "
                             "texture")
        if taps and rotation == "incremental":
            raise ValueError("the anisotropic filter reads A's registers, which rotation "
                             "'incremental' does not have: use 'canonical' or 'first_column', "
                             "or taps=0")
        kinds = ("sphere",) * spheres + ("horizontal",) * horizontal + \
            ("plane",) * (surfaces - spheres - horizontal)
        self._map = RegisterMap(formats, kinds, counter_bits, rotation, slabs,
                                object_horizontal, colour=texture is not None,
                                video=video is not None, footprint=taps > 0)
        if reset_registers is not None:
            reset_registers = self._map.checked_values(reset_registers)
        self._parameters = dict(formats=formats, surfaces=surfaces, counter_bits=counter_bits,
                                rotation=rotation, horizontal=horizontal, spheres=spheres,
                                objects=objects, slabs=slabs,
                                object_horizontal=object_horizontal, texture=texture,
                                video=video, clocks_per_pixel=clocks_per_pixel,
                                colour_multipliers=colour_multipliers,
                                colour_pipelined=colour_pipelined,
                                reset_registers=reset_registers, taps=taps)

    def __eq__(self, other):
        return isinstance(other, ProcessorConfig) and self.parameters == other.parameters

    def __hash__(self):
        return hash(repr(self))

    def __repr__(self):
        shown = [f"{name}={value!r}" for name, value in self._parameters.items()
                 if name not in ("formats", "texture", "reset_registers")]
        if self._parameters["reset_registers"] is not None:
            shown.append("reset_registers=<a set>")
        return f"ProcessorConfig({', '.join(shown)})"

    @property
    def formats(self):
        return self._parameters["formats"]

    @property
    def parameters(self):
        """The constructor's arguments, defaults filled in."""
        return dict(self._parameters)

    @property
    def texture(self):
        """The colour stage's texture, or None without one."""
        return self._parameters["texture"]

    @property
    def register_map(self):
        return self._map

    @property
    def surfaces(self):
        return self._map.surfaces

    @property
    def objects(self):
        return self._map.objects

    @property
    def face_bits(self):
        return face_bits(self._map.slabs)

    @property
    def clocks_per_pixel(self):
        return self._parameters["clocks_per_pixel"]

    @property
    def taps(self):
        """M, the anisotropic filter's taps a pixel; 0 for the isotropic filter."""
        return self._parameters["taps"]

    @property
    def lanes(self):
        """The units of the hardware, :class:`Lane` s: each run of units of one kind in the
        register map's order, cut into groups of ``clocks_per_pixel``. An object lane has the
        most slabs of the units it serves; a unit of fewer leaves the others open."""
        kinds = [(kind, 0) for kind in self._map.surface_kinds] + \
            [("object", n) for n in self._map.slabs]
        lanes, n = [], self.clocks_per_pixel
        for k, (kind, slabs) in enumerate(kinds):
            if lanes and lanes[-1].kind == kind and len(lanes[-1].units) < n:
                lanes[-1] = Lane(kind, max(slabs, lanes[-1].slabs), lanes[-1].units + (k,))
            else:
                lanes.append(Lane(kind, slabs, (k,)))
        return tuple(lanes)

    @property
    def unit_latencies(self):
        """Each surface unit's latency, then each object unit's."""
        fm = self.formats
        return tuple([SphereUnit.latency_for(fm) if kind == "sphere"
                      else SurfaceUnit.latency_for(fm, kind)
                      for kind in self._map.surface_kinds] +
                     [ObjectUnit.latency_for(fm, n, self._map.object_horizontal)
                      for n in self._map.slabs])

    @property
    def colour_parameters(self):
        """The colour stage's arguments, None without one."""
        if self.texture is None:
            return None
        return dict(formats=self.formats, texture=self.texture,
                    faces=tuple(2 * n for n in self._map.slabs),
                    object_bits=NearestHit.object_bits(self.objects), face_bits=self.face_bits,
                    pipelined=self._parameters["colour_pipelined"],
                    multipliers=self._parameters["colour_multipliers"],
                    taps=self.taps, surfaces=self.surfaces, clocks=self.clocks_per_pixel)

    @property
    def nearest_parameters(self):
        return dict(surfaces=self.surfaces, q_bits=self.formats.lam.width,
                    objects=self.objects, face_bits=self.face_bits)

    def stages(self):
        """(unit name, first stage, latency) in pipeline order, stages counted from the
        raster's counters."""
        colour = self.colour_parameters
        stages, start = [], 0
        n = self.clocks_per_pixel
        for name, latency in (("view unit", ViewUnit.latency_for(self._map)),
                              ("surface units", max(self.unit_latencies)),
                              *((("gather", n),) if n > 1 else ()),
                              ("nearest hit", NearestHit.latency_for(**self.nearest_parameters)),
                              ("eq. 20", Intersect.latency_for(self.formats)),
                              *((("colour", ColourStage.latency_for(**colour)),)
                                if colour else ())):
            stages.append((name, start, latency))
            start += latency
        return stages

    def stage(self, name):
        """The first stage of the unit ``name`` of :meth:`stages`."""
        return next(start for unit, start, _ in self.stages() if unit == name)

    @property
    def latency(self):
        """Cycles from the raster's counters reaching a pixel to its result at ``out``."""
        _, start, latency = self.stages()[-1]
        return start + latency

    @property
    def video_latency(self):
        """Cycles by which ``out.tmds`` follows the rest of ``out``; None without DVI."""
        return None if self._parameters["video"] is None else DVIEncoder.latency_for()

    @property
    def output_layout(self):
        return output_layout(self.formats, self.surfaces, self._map.slabs,
                             self.texture is not None, self._parameters["video"] == "dvi")

    @property
    def signature(self):
        """The ports of the :class:`Processor` this configuration builds."""
        return wiring.Signature({
            "reg_addr": In(self._map.addr_bits),
            "reg_data": In(self._map.data_bits),
            "reg_we": In(1),
            "run": In(1),
            "pending": Out(1),
            "unknown_writes": Out(16),
            "out": Out(self.output_layout),
        })

    def build(self):
        """The :class:`Processor` this configuration describes."""
        return Processor(self)


def processor_for(scene, *, formats=None, surfaces=None, spheres=None, horizontal=None,
                  rotation="canonical", objects=None, slabs=None, colour=True, video=None,
                  counter_bits=12, clocks_per_pixel=1, colour_multipliers=True,
                  colour_pipelined=None, taps=None):
    """The configuration of the smallest processor that draws ``scene`` and the flights
    through it, with any of its choices given explicitly instead.

    By default: a surface unit for each of the scene's surfaces, its spheres first, then its
    leading horizontal planes on units with G = V_y, the others on plane units; an object unit
    for each of its objects with as many slabs as it has, slab 0 horizontal where every
    object's is; and the scene's texture in a colour stage. A unit given beyond the scene's
    (``surfaces``, ``objects``) draws planes, or has the largest object's slabs (3 without
    objects), and is left empty by the host.

    Parameters
    ----------
    scene : golden.scene.Scene
    formats : golden.formats.Formats or None
    surfaces, spheres, horizontal, objects : int or None
        ``ProcessorConfig``'s, None for the scene's.
    slabs : int or None
        Slabs of every object unit, None for each object's own.
    rotation, video, counter_bits, clocks_per_pixel, colour_multipliers, colour_pipelined, taps
        ``ProcessorConfig``'s.
    colour : bool
        With the colour stage, drawing the scene's texture (default True).

    Raises
    ------
    ValueError
        If the scene cannot be drawn by the processor asked for: fewer units than it has
        surfaces or objects, fewer slabs than an object has, or a sphere after a plane (a
        processor's sphere units come first); more units or slabs than the scene file
        allows; or if ``ProcessorConfig`` refuses a parameter. A message about one of the
        parameters above begins ``name = value:``.
    """
    kinds = [surface.kind for surface in scene.surfaces]
    scene_spheres = kinds.count("sphere")
    if kinds[:scene_spheres] != ["sphere"] * scene_spheres:
        raise ValueError(f"the scene's surfaces are {', '.join(kinds)}: a processor's sphere "
                         f"units come first, so its spheres must")
    if surfaces is not None and not 1 <= surfaces <= SURFACE_LIMIT:
        raise ValueError(f"surfaces = {surfaces}: must be a number of surface units, 1 to "
                         f"{SURFACE_LIMIT}")
    if surfaces is not None and surfaces < len(kinds):
        raise ValueError(f"surfaces = {surfaces}: the scene has {len(kinds)} surfaces, each "
                         f"drawn by a unit of its own; give at least {len(kinds)}, or leave "
                         f"it out")
    surfaces = len(kinds) if surfaces is None else surfaces
    spheres = scene_spheres if spheres is None else spheres
    if not 0 <= spheres <= surfaces:
        raise ValueError(f"spheres = {spheres}: must be a number of sphere units in "
                         f"[0, {surfaces}], no more than the surface units")
    if horizontal is None:
        horizontal = 0
        while spheres + horizontal < len(kinds) and kinds[spheres + horizontal] == "horizontal":
            horizontal += 1
    if not 0 <= horizontal <= surfaces - spheres:
        raise ValueError(f"horizontal = {horizontal}: must be a number of units in "
                         f"[0, {surfaces - spheres}], the {surfaces} surface units less the "
                         f"{spheres} sphere units")
    needed = [len(obj.slabs) for obj in scene.objects]
    if objects is not None and not len(needed) <= objects <= OBJECT_LIMIT:
        raise ValueError(f"objects = {objects}: must be a number of object units, from the "
                         f"scene's {len(needed)} objects to {OBJECT_LIMIT}")
    if slabs is not None and not max(needed, default=1) <= slabs <= SLAB_LIMIT:
        raise ValueError(f"slabs = {slabs}: must be a number of slabs per object unit, from "
                         f"the scene's largest object's {max(needed, default=1)} to "
                         f"{SLAB_LIMIT}")
    objects = len(needed) if objects is None else objects
    if not isinstance(clocks_per_pixel, int) or \
            not 1 <= clocks_per_pixel <= CLOCKS_PER_PIXEL_LIMIT:
        raise ValueError(f"clocks_per_pixel = {clocks_per_pixel}: must be a number of clocks "
                         f"per pixel, 1 to {CLOCKS_PER_PIXEL_LIMIT}")
    if taps is not None and (not isinstance(taps, int) or taps < 0 or taps & (taps - 1) or
                             taps == 1 or taps > clocks_per_pixel):
        raise ValueError(f"taps = {taps}: must be 0 (the isotropic filter) or a power of two "
                         f"from 2 to the clocks a pixel, {clocks_per_pixel}")
    if taps and not colour:
        raise ValueError(f"taps = {taps}: the anisotropic filter is the colour stage's; "
                         f"leave out --no-colour, or give 0")
    if taps and rotation == "incremental":
        raise ValueError(f"taps = {taps}: the anisotropic filter reads A's registers, which "
                         f"rotation 'incremental' does not have: use 'canonical' or "
                         f"'first_column', or give 0")
    per_unit = tuple([slabs] * objects if slabs is not None else
                     needed + [max(needed, default=3)] * (objects - len(needed)))
    flat = bool(scene.objects) and all(obj.slabs[0].horizontal for obj in scene.objects)
    return ProcessorConfig(formats, surfaces=surfaces, counter_bits=counter_bits,
                           rotation=rotation, horizontal=horizontal, spheres=spheres,
                           objects=objects, slabs=per_unit, object_horizontal=flat,
                           texture=scene.shading.texture if colour else None, video=video,
                           clocks_per_pixel=clocks_per_pixel,
                           colour_multipliers=colour_multipliers,
                           colour_pipelined=colour_pipelined, taps=taps if colour else 0)


class Processor(wiring.Component):
    """The top level: raster generator, view-vector unit, rotation, K surface units with their
    dividers, object units, nearest hit, the eq. 20 unit, and with a texture the colour stage
    and a DVI encoder, fed by the frame registers; as :class:`ProcessorConfig` describes.

    Parameters
    ----------
    config : ProcessorConfig
    colour_stage : callable
        Makes the colour stage from ``config.colour_parameters``: :class:`hdl.colour.ColourStage`
        by default. ``sim.fpga.fit`` gives one of the stage's ports and no logic, to count the
        rest of the processor without it.

    Members
    -------
    reg_addr, reg_data, reg_we : In
        The frame-register write port, with its commit address (see ``RegisterFile``).
    run : In(1)
        Runs the raster; the first frame's pixel (0, 0) reaches the raster's counters
        ``golden.frames.START_CYCLES`` cycles after the first cycle it is high, and a frame
        that ends with it low is the last until it is high again.
    pending : Out(1)
        A committed register set waits for the next frame.
    unknown_writes : Out(16)
        Writes to unknown register addresses so far.
    out : Out(config.output_layout)
    """

    def __init__(self, config, *, colour_stage=ColourStage):
        if not isinstance(config, ProcessorConfig):
            raise ValueError(f"a processor is built from a ProcessorConfig, not {config!r}")
        self._config = config
        self._colour_stage = colour_stage
        super().__init__(config.signature)

    @property
    def config(self):
        return self._config

    def elaborate(self, platform):
        m = Module()
        config, regmap = self._config, self._config.register_map
        m.submodules.regs = regs = RegisterFile(regmap, config.parameters["reset_registers"])
        n = config.clocks_per_pixel
        m.submodules.raster = raster = Raster(counter_bits=regmap.counter_bits,
                                              clocks_per_pixel=n)
        self._phases = {}
        active = regs.active
        m.d.comb += [
            regs.addr.eq(self.reg_addr),
            regs.data.eq(self.reg_data),
            regs.we.eq(self.reg_we),
            regs.swap.eq(raster.frame_end),
            self.pending.eq(regs.pending),
            self.unknown_writes.eq(regs.unknown_writes),
            raster.run.eq(self.run),
        ]
        for name in RegisterMap.TIMING:
            m.d.comb += getattr(raster, name).eq(active[name])

        m.submodules.view = view = ViewUnit(regmap, stepped=n > 1)
        if n > 1:
            m.d.comb += view.step.eq(raster.phase == 0)
        m.d.comb += [
            view.first_col.eq(raster.first_col),
            view.first_row.eq(raster.first_row),
            view.regs.eq(active),
        ]
        nearest = self._units(m, view.vg, active, raster.phase)

        # V_g waits for its lambda; the pixel's index and hit wait for its point.
        m.submodules.vg_delay = vg_delay = Delay(
            view.vg.shape(), config.stage("eq. 20") - config.stage("surface units"))
        m.submodules.intersect = intersect = Intersect(config.formats)
        m.d.comb += [
            vg_delay.i.eq(view.vg),
            intersect.vg.eq(vg_delay.o),
            intersect.lam.eq(nearest.best_q),
            intersect.hit.eq(nearest.hit),
            *(intersect.eye[i].eq(active[regmap.eye(i)]) for i in range(3)),
        ]

        # The nearest's answer waits for P: the pixel's fields, straight from registers to the
        # output, with no logic in front of the routes that cross the die.
        m.submodules.result_delay = result_delay = Delay(_result_layout(nearest),
                                                         intersect.latency)
        m.submodules.tag_delay = tag_delay = Delay(RasterTag, config.latency)
        m.d.comb += [
            *(result_delay.i[name].eq(getattr(nearest, port))
              for name, port in _RESULT_PORTS.items()),
            tag_delay.i.eq(raster.tag),
            self.out.tag.eq(tag_delay.o),
        ]
        if config.texture is None:
            m.d.comb += [self.out[name].eq(result_delay.o[name]) for name in _RESULT_PORTS]
            m.d.comb += self.out.p.eq(intersect.p)
        else:
            self._colour(m, active, result_delay.o, intersect.p, vg_delay.o, raster.phase)
        return m

    def _clock_at(self, m, phase, stage):
        """The clock, 0 to N - 1, of the pixel at ``stage`` of the pipeline, from the raster's
        ``phase``: (phase - stage) mod N, a small table."""
        n = self._config.clocks_per_pixel
        offset = stage % n
        if offset not in self._phases:
            self._phases[offset] = clock = Signal(range(n), name=f"clock_at_{offset}")
            with m.Switch(phase):
                for v in range(n):
                    with m.Case(v):
                        m.d.comb += clock.eq((v - offset) % n)
        return self._phases[offset]

    def _units(self, m, vg, active, phase):
        """The lanes, fed V_g and each clock the registers of the unit it serves, their
        answers aligned and, at N > 1, gathered into the nearest hit; returns the nearest
        hit."""
        config = self._config
        fm, n = config.formats, config.clocks_per_pixel
        m.submodules.nearest = nearest = NearestHit(**config.nearest_parameters)
        m.d.comb += nearest.q_min.eq(active["lam_min"])
        unit_out = data.StructLayout({**{name: member.shape for name, member in
                                         answer_members(fm).items()},
                                      "face": nearest.best_face.shape()})
        aligned = max(config.unit_latencies)
        start = config.stage("surface units")
        for number, lane in enumerate(config.lanes):
            unit, stages = self._lane_unit(m, lane, number)
            m.d.comb += unit.vg.eq(vg)
            for port, registers in self._lane_registers(lane).items():
                name, index = port
                target = getattr(unit, name)
                for i in index:
                    target = target[i]
                values = [C(0) if register is None else active[register]
                          for register in registers]
                if n == 1:
                    m.d.comb += target.eq(values[0])
                else:
                    m.d.comb += target.eq(
                        Array(values)[self._clock_at(m, phase, start + stages[name])])
            m.submodules[f"align{lane.units[0]}"] = align = Delay(unit_out,
                                                                  aligned - unit.latency)
            m.d.comb += [*(align.i[name].eq(getattr(unit, name)) for name in ANSWER),
                         align.i.face.eq(unit.face if lane.kind == "object" else 0)]
            answers = [align.o] if n == 1 else \
                self._gather(m, align.o, lane, self._clock_at(m, phase, start + aligned))
            for k, answer in zip(lane.units, answers):
                m.d.comb += [*(getattr(nearest, name)[k].eq(answer[name]) for name in ANSWER),
                             nearest.face[k].eq(answer.face)]
        return nearest

    def _gather(self, m, answer, lane, clock):
        """A lane's answers, one a clock, held together for the pixel's N clocks from the one
        after its last: a shift register and a bank loaded on that last clock."""
        n = self._config.clocks_per_pixel
        shifted = [answer]
        for i in range(n - 1):
            stage = Signal.like(answer, name=f"gather{lane.units[0]}_{i}")
            m.d.sync += stage.eq(shifted[-1])
            shifted.append(stage)
        bank = [Signal.like(answer, name=f"answer{k}") for k in lane.units]
        with m.If(clock == n - 1):
            m.d.sync += [held.eq(shifted[n - 1 - c]) for c, held in enumerate(bank)]
        return bank

    def _lane_unit(self, m, lane, number):
        """The unit of ``lane``, and its ``register_stages``."""
        fm, regmap = self._config.formats, self._config.register_map
        first = lane.units[0]
        if lane.kind == "object":
            unit = ObjectUnit(fm, lane.slabs, regmap.object_horizontal)
            stages = ObjectUnit.register_stages(fm)
            name = f"object{first - self._config.surfaces}"
        elif lane.kind == "sphere":
            unit, stages, name = SphereUnit(fm), SphereUnit.register_stages(fm), f"surface{first}"
        else:
            unit = SurfaceUnit(fm, lane.kind)
            stages, name = SurfaceUnit.register_stages(fm, lane.kind), f"surface{first}"
        m.submodules[name if self._config.clocks_per_pixel == 1 else f"lane{number}"] = unit
        return unit, stages

    def _lane_registers(self, lane):
        """{(port, index): the register feeding it for each unit the lane serves, None for
        a slab the unit does not have (zero: its faces open)}, ``index`` the path into the
        port's array."""
        regmap = self._config.register_map
        surfaces = self._config.surfaces
        ports = {}
        for k in lane.units:
            if lane.kind == "object":
                j = k - surfaces
                feeds = [(("closed", ()), regmap.closed(j))]
                for s in range(lane.slabs):
                    has = s < regmap.slabs[j]
                    if not regmap.slab_horizontal(s):
                        feeds += [(("normal", (s, i)), regmap.slab_normal(j, s, i) if has
                                   else None) for i in range(3)]
                    feeds += [(("f_hi", (s,)), regmap.f_hi(j, s) if has else None),
                              (("f_lo", (s,)), regmap.f_lo(j, s) if has else None)]
            else:
                feeds = [(("f", ()), regmap.f(k))]
                if lane.kind == "plane":
                    feeds += [(("normal", (i,)), regmap.normal(k, i)) for i in range(3)]
                elif lane.kind == "sphere":
                    feeds += [(("w", (i,)), regmap.w(k, i)) for i in range(3)]
                    feeds += [(("k", ()), regmap.k(k)), (("d0", ()), regmap.d0(k))]
            for port, register in feeds:
                ports.setdefault(port, []).append(register)
        return ports

    def _colour(self, m, active, result, p, vg, phase):
        """The colour stage, fed the answer and V_g beside it (V_y alone for the isotropic
        filter), and the answer waiting for its colour at the output; with DVI, the encoder
        after it."""
        config, regmap = self._config, self._config.register_map
        m.submodules.colour = colour = self._colour_stage(**config.colour_parameters)
        axes = range(3) if config.taps else (1,)
        delays = {}
        for i in axes:
            m.submodules[f"v{'xyz'[i]}_delay"] = delays[i] = Delay(
                vg[i].shape(), Intersect.latency_for(config.formats))
            m.d.comb += delays[i].i.eq(vg[i])
        answer = data.StructLayout({**{name: field.shape for name, field in result.shape()},
                                    "p": p.shape()})
        m.submodules.answer_delay = answer_delay = Delay(answer, colour.latency)
        m.d.comb += [
            colour.vy.eq(delays[1].o),
            *(getattr(colour, name).eq(result[name])
              for name in ("hit", "oor", "object", "face", "lam")),
            colour.x.eq(p[0]),
            colour.z.eq(p[2]),
            *(answer_delay.i[name].eq(result[name]) for name in _RESULT_PORTS),
            answer_delay.i.p.eq(p),
            *(self.out[name].eq(answer_delay.o[name]) for name in _RESULT_PORTS),
            self.out.p.eq(answer_delay.o.p),
            self.out.rgb.eq(colour.rgb),
            *(getattr(colour, name).eq(active[name]) for name in RegisterMap.COLOUR),
        ]
        faces = [(j, f) for j, slabs in enumerate(regmap.slabs) for f in range(2 * slabs)]
        m.d.comb += [colour.face_rgb[n].eq(active[regmap.face_rgb(j, f)])
                     for n, (j, f) in enumerate(faces)]
        if config.taps:
            m.d.comb += [
                colour.vx.eq(delays[0].o), colour.vz.eq(delays[2].o),
                colour.surface.eq(result["surface"]),
                colour.clock.eq(self._clock_at(m, phase, config.stage("colour"))),
                *(colour.a[i].eq(active[regmap.a(c)]) for i, c in enumerate(A_REGISTERS)),
                *(colour.steps[k][name].eq(active[regmap.footprint_step(k, name)])
                  for k in range(regmap.surfaces) for name in STEP_LAYOUT.members),
            ]
        if config.video_latency is not None:
            # A pulse is high on the wire where its bit of sync_high is set, else low.
            held = config.clocks_per_pixel > 1
            m.submodules.dvi = dvi = DVIEncoder(held)
            if held:
                last = self._clock_at(m, phase, config.latency + TMDSEncoder.COUNT_STAGE)
                m.d.comb += dvi.last.eq(last == config.clocks_per_pixel - 1)
            m.d.comb += [
                dvi.rgb.eq(self.out.rgb),
                dvi.de.eq(self.out.tag.de),
                dvi.hsync.eq(~(self.out.tag.hsync ^ active["sync_high"][0])),
                dvi.vsync.eq(~(self.out.tag.vsync ^ active["sync_high"][1])),
                self.out.tmds.eq(dvi.lanes),
            ]


#: The pixel's fields of the output that the nearest hit decides, and its port for each.
_RESULT_PORTS = {"hit": "hit", "oor": "oor", "surface": "index", "object": "object",
                 "face": "best_face", "lam": "best_q"}


def _result_layout(nearest):
    return data.StructLayout({name: getattr(nearest, port).shape()
                              for name, port in _RESULT_PORTS.items()})
