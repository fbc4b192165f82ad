# amaranth: UnusedElaboratable=no
# (The units are built in __init__ for their latencies; a processor that is only described,
# for its latency, registers or build key, is never elaborated.)
"""The special processor: one ray per pixel, one pixel per clock."""

from amaranth.hdl import Module
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from golden.formats import Formats
from golden.shading import Texture
from golden.tmds import LANES, SYMBOL_BITS

from .colour import ColourStage
from .delay import Delay
from .intersect import Intersect
from .nearest import NearestHit
from .raster import Raster, RasterTag
from .regs import RegisterFile, RegisterMap
from .shapes import shape_of
from .solid import ObjectUnit
from .sphere import SphereUnit
from .surface import ANSWER, SurfaceUnit, answer_members
from .tmds import DVIEncoder
from .view import ROTATIONS, ViewUnit


__all__ = ["Processor", "output_layout", "face_bits"]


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


class Processor(wiring.Component):
    """The top level: raster generator, view-vector unit, rotation, K surface units with their
    dividers, nearest hit, and the eq. 20 unit, fed by the frame registers.

    Each pixel is a hit (``hit``), out of range (``oor``: a surface is met but the accuracy
    rule cannot be guaranteed, or lambda is beyond its range) or sky (neither); see
    ``golden.fixed``. Units of different latencies (a sphere unit is longer than a plane unit)
    are aligned by delaying the shorter ones' results.

    Every pixel leaves ``latency`` cycles after the raster reaches it, with its sync signals
    delayed alike; the pipeline never stalls. The register bank swaps at each frame boundary, so
    the timing must leave the pipeline at least ``latency`` cycles of blanking after the last
    active pixel to drain; the host checks it.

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
        How many of the K surface units, the first ones, are sphere units (default 0).
    horizontal : int
        How many of the units after the spheres are specialized to horizontal planes
        (G = V_y, eq. 13); the others draw any plane (default 0).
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
    out : Out(output_layout(formats, surfaces, slabs, texture is not None, video == "dvi"))
    """

    def __init__(self, formats=None, surfaces=2, counter_bits=12, rotation="canonical",
                 horizontal=0, spheres=0, objects=0, slabs=3, object_horizontal=False,
                 texture=None, video=None):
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
        self._formats = formats
        self._parameters = dict(formats=formats, surfaces=surfaces, counter_bits=counter_bits,
                                rotation=rotation, horizontal=horizontal, spheres=spheres,
                                objects=objects, slabs=slabs,
                                object_horizontal=object_horizontal, texture=texture,
                                video=video)
        kinds = ("sphere",) * spheres + ("horizontal",) * horizontal + \
            ("plane",) * (surfaces - spheres - horizontal)
        self._map = RegisterMap(formats, kinds, counter_bits, rotation, slabs,
                                object_horizontal, colour=texture is not None,
                                video=video is not None)
        self._view = ViewUnit(self._map)
        self._surface_units = [SphereUnit(formats) if kind == "sphere"
                               else SurfaceUnit(formats, kind) for kind in kinds]
        self._object_units = [ObjectUnit(formats, n, object_horizontal) for n in slabs]
        self._nearest = NearestHit(surfaces=surfaces, q_bits=formats.lam.width,
                                   objects=objects, face_bits=face_bits(slabs))
        self._intersect = Intersect(formats)
        self._texture = texture
        self._colour = None if texture is None else ColourStage(
            formats, texture, tuple(2 * n for n in slabs),
            object_bits=NearestHit.object_bits(objects), face_bits=face_bits(slabs))
        self._dvi = DVIEncoder() if video == "dvi" else None
        super().__init__({
            "reg_addr": In(self._map.addr_bits),
            "reg_data": In(self._map.data_bits),
            "reg_we": In(1),
            "run": In(1),
            "pending": Out(1),
            "unknown_writes": Out(16),
            "out": Out(output_layout(formats, surfaces, slabs, texture is not None,
                                     video == "dvi")),
        })

    @property
    def formats(self):
        return self._formats

    @property
    def parameters(self):
        """The constructor's arguments, defaults filled in: two processors with equal
        parameters elaborate to the same hardware."""
        return dict(self._parameters)

    @property
    def texture(self):
        """The colour stage's texture, or None without one."""
        return self._texture

    @property
    def video_latency(self):
        """Cycles by which ``out.tmds`` follows the rest of ``out``; None without DVI."""
        return None if self._dvi is None else self._dvi.latency

    @property
    def register_map(self):
        return self._map

    @property
    def surfaces(self):
        return self._map.surfaces

    def stages(self):
        """(unit name, first stage, latency) in pipeline order, stages counted from the
        raster's counters."""
        stages, start = [], 0
        for name, latency in (("view unit", self._view.latency),
                              ("surface units", self._units_latency),
                              ("nearest hit", self._nearest.latency),
                              ("eq. 20", self._intersect.latency),
                              *((("colour", self._colour.latency),) if self._colour else ())):
            stages.append((name, start, latency))
            start += latency
        return stages

    @property
    def objects(self):
        return self._map.objects

    @property
    def _units(self):
        return self._surface_units + self._object_units

    @property
    def _units_latency(self):
        return max(unit.latency for unit in self._units)

    def _stage(self, name):
        return next(start for unit, start, _ in self.stages() if unit == name)

    @property
    def latency(self):
        """Cycles from the raster's counters reaching a pixel to its result at ``out``."""
        _, start, latency = self.stages()[-1]
        return start + latency

    def elaborate(self, platform):
        m = Module()
        m.submodules.regs = regs = RegisterFile(self._map)
        m.submodules.raster = raster = Raster(counter_bits=self._map.counter_bits)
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

        m.submodules.view = view = self._view
        m.d.comb += [
            view.first_col.eq(raster.first_col),
            view.first_row.eq(raster.first_row),
            view.regs.eq(active),
        ]

        m.submodules.nearest = nearest = self._nearest
        unit_out = data.StructLayout({**{name: member.shape for name, member in
                                         answer_members(self._formats).items()},
                                      "face": nearest.best_face.shape()})
        surfaces = self.surfaces
        for k, unit in enumerate(self._units):
            m.submodules[f"surface{k}" if k < surfaces else f"object{k - surfaces}"] = unit
            m.d.comb += unit.vg.eq(view.vg)
            if k >= surfaces:
                j = k - surfaces
                for s in range(self._map.slabs[j]):
                    if f"o{j}_{s}_n0" in self._map.addresses:
                        for i in range(3):
                            m.d.comb += unit.normal[s][i].eq(active[f"o{j}_{s}_n{i}"])
                    m.d.comb += [unit.f_hi[s].eq(active[f"o{j}_{s}_hi"]),
                                 unit.f_lo[s].eq(active[f"o{j}_{s}_lo"])]
                m.d.comb += unit.closed.eq(active[f"o{j}_closed"])
            else:
                m.d.comb += unit.f.eq(active[f"f{k}"])
            if "normal" in unit.signature.members and k < surfaces:
                for i in range(3):
                    m.d.comb += unit.normal[i].eq(active[f"n{k}_{i}"])
            if "w" in unit.signature.members:
                for i in range(3):
                    m.d.comb += unit.w[i].eq(active[f"w{k}_{i}"])
                m.d.comb += [unit.k.eq(active[f"k{k}"]), unit.d0.eq(active[f"d0_{k}"])]
            m.submodules[f"align{k}"] = align = Delay(unit_out,
                                                      self._units_latency - unit.latency)
            for name in ANSWER:
                m.d.comb += [getattr(align.i, name).eq(getattr(unit, name)),
                             getattr(nearest, name)[k].eq(getattr(align.o, name))]
            m.d.comb += [align.i.face.eq(unit.face if k >= surfaces else 0),
                         nearest.face[k].eq(align.o.face)]

        m.d.comb += nearest.q_min.eq(active["lam_min"])

        # V_g waits for its lambda; the pixel's index and hit wait for its point.
        m.submodules.vg_delay = vg_delay = Delay(
            view.vg.shape(), self._stage("eq. 20") - self._stage("surface units"))
        m.submodules.intersect = intersect = self._intersect
        m.d.comb += [
            vg_delay.i.eq(view.vg),
            intersect.vg.eq(vg_delay.o),
            intersect.lam.eq(nearest.best_q),
            intersect.hit.eq(nearest.hit),
        ]
        for i in range(3):
            m.d.comb += intersect.eye[i].eq(active[f"eye{i}"])

        # The nearest's answer waits for P: the pixel's fields, straight from registers to the
        # output, with no logic in front of the routes that cross the die.
        result = data.StructLayout({"hit": 1, "oor": 1, "surface": nearest.index.shape(),
                                    "object": nearest.object.shape(),
                                    "face": nearest.best_face.shape(),
                                    "lam": nearest.best_q.shape()})
        m.submodules.result_delay = result_delay = Delay(result, intersect.latency)
        m.submodules.tag_delay = tag_delay = Delay(RasterTag, self.latency)
        m.d.comb += [
            result_delay.i.hit.eq(nearest.hit),
            result_delay.i.oor.eq(nearest.oor),
            result_delay.i.surface.eq(nearest.index),
            result_delay.i.object.eq(nearest.object),
            result_delay.i.face.eq(nearest.best_face),
            result_delay.i.lam.eq(nearest.best_q),
            tag_delay.i.eq(raster.tag),
            self.out.tag.eq(tag_delay.o),
        ]
        answer = data.StructLayout({**{name: field.shape for name, field in result},
                                    "p": intersect.p.shape()})
        if self._colour is None:
            m.d.comb += [getattr(self.out, name).eq(getattr(result_delay.o, name))
                         for name, _ in result]
            m.d.comb += self.out.p.eq(intersect.p)
            return m

        # The colour stage takes the answer and V_y beside it; the answer waits for the colour.
        m.submodules.colour = colour = self._colour
        m.submodules.vy_delay = vy_delay = Delay(view.vg[1].shape(), intersect.latency)
        m.submodules.answer_delay = answer_delay = Delay(answer, colour.latency)
        m.d.comb += [
            vy_delay.i.eq(vg_delay.o[1]),
            colour.vy.eq(vy_delay.o),
            colour.hit.eq(result_delay.o.hit),
            colour.oor.eq(result_delay.o.oor),
            colour.object.eq(result_delay.o.object),
            colour.face.eq(result_delay.o.face),
            colour.lam.eq(result_delay.o.lam),
            colour.x.eq(intersect.p[0]),
            colour.z.eq(intersect.p[2]),
            *(getattr(answer_delay.i, name).eq(getattr(result_delay.o, name))
              for name, _ in result),
            answer_delay.i.p.eq(intersect.p),
            *(getattr(self.out, name).eq(getattr(answer_delay.o, name)) for name, _ in result),
            self.out.p.eq(answer_delay.o.p),
            self.out.rgb.eq(colour.rgb),
        ]
        for name in ("lod_offset", "haze_offset", "haze_on", "sky_scale", "sky_horizon",
                     "sky_zenith", "haze"):
            m.d.comb += getattr(colour, name).eq(active[name])
        first = 0
        for j, slabs in enumerate(self._map.slabs):
            for f in range(2 * slabs):
                m.d.comb += colour.face_rgb[first + f].eq(active[f"rgb{j}_{f}"])
            first += 2 * slabs
        if self._dvi is not None:
            # A pulse is high on the wire where its bit of sync_high is set, else low.
            m.submodules.dvi = dvi = self._dvi
            m.d.comb += [
                dvi.rgb.eq(self.out.rgb),
                dvi.de.eq(self.out.tag.de),
                dvi.hsync.eq(~(self.out.tag.hsync ^ active["sync_high"][0])),
                dvi.vsync.eq(~(self.out.tag.vsync ^ active["sync_high"][1])),
                self.out.tmds.eq(dvi.lanes),
            ]
        return m
