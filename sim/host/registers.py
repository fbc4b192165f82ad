"""The host's register values: what it writes for a scene on a given processor."""

from golden.frames import timing_registers
from golden.qformat import to_unsigned
from golden.scene import SceneError
from golden.shading import pack_rgb
from hdl.footprint import STEP_LAYOUT
from hdl.raster import MIN_H_TOTAL


__all__ = ["check_timing", "register_values", "register_writes"]


def check_timing(processor, timing):
    """Raise ``SceneError`` unless ``processor`` can draw frames of ``timing``: lines of at
    least ``hdl.raster.MIN_H_TOTAL`` cycles, totals its counters hold, and blanking after the
    last active pixel for the pipeline to drain before the registers of the next frame take
    over."""
    if timing.h_total < MIN_H_TOTAL:
        raise SceneError(f"timing: h_total = {timing.h_total}: the raster needs lines of at "
                         f"least {MIN_H_TOTAL} cycles")
    bits = processor.register_map.counter_bits
    limit = (1 << bits) - 1
    if timing.h_total > limit or timing.v_total > limit:
        raise SceneError(f"timing: h_total = {timing.h_total}, v_total = {timing.v_total}; "
                         f"the raster's {bits}-bit counters hold totals of at most {limit}")
    drain = ((timing.v_total - timing.height) * timing.h_total + timing.h_total - timing.width) \
        * processor.clocks_per_pixel
    if drain < processor.latency:
        raise SceneError(f"timing: {drain} blanking cycles follow the last active pixel, "
                         f"fewer than the pipeline latency of {processor.latency} cycles; the "
                         f"registers of the next frame would reach pixels still in the "
                         f"pipeline; add blanking lines (v_total)")


def register_values(register_map, regs, timing):
    """Every register's value, by name, for golden ``FrameRegisters`` ``regs`` and a
    ``golden.scene.Timing``. The constants of the specialized forms are exact integer products
    of the quantized registers, so every form computes the same sums. Surface units beyond the
    scene's are disabled: F = 0 never hits.

    Raises
    ------
    SceneError
        If the scene has more surfaces than the processor has units, a sphere where its unit
        draws planes or the other way round, or a tilted plane for a horizontal unit; or more
        objects than object units, more slabs than they have, or no horizontal slab where
        their slab 0 is horizontal.
    """
    kinds = register_map.surface_kinds
    if len(regs.kinds) > len(kinds):
        raise SceneError(f"surface: the scene has {len(regs.kinds)} surfaces, but this "
                         f"processor has {len(kinds)} surface units")
    a = regs.a
    u3, v0, w0, pitch = regs.view
    rm = register_map
    values = {rm.a(i): v for i, v in enumerate(a)}
    values.update(u3=u3, v0=v0, w0=w0, pitch=pitch)
    for i in range(3):
        values[rm.col0(i)] = a[3 * i] * u3
        values[rm.base(i)] = a[3 * i] * u3 + a[3 * i + 1] * v0 + a[3 * i + 2] * w0
        values[rm.drow(i)] = a[3 * i + 1] * pitch
        values[rm.dcol(i)] = a[3 * i + 2] * pitch
    values.update({rm.eye(i): v for i, v in enumerate(regs.eye)})
    one = 1 << register_map.formats.coef_frac
    for k, kind in enumerate(kinds):
        drawn = k < len(regs.kinds)
        if drawn and (regs.kinds[k] == "sphere") != (kind == "sphere"):
            raise SceneError(f"surface[{k}]: surface unit {k} of this processor draws "
                             f"{'spheres' if kind == 'sphere' else 'planes'}, but the scene's "
                             f"surface[{k}] is a {regs.kinds[k]}; list the spheres first, one "
                             f"for each sphere unit")
        normal = regs.normals[k] if drawn else (0, 0, 0)
        if kind == "horizontal" and drawn and tuple(normal) != (0, one, 0):
            raise SceneError(f"surface[{k}]: surface unit {k} of this processor draws only "
                             f"horizontal planes, normal (0, 1, 0); list the horizontal "
                             f"surfaces first, one for each horizontal unit")
        name = rm.w if kind == "sphere" else rm.normal
        values.update({name(k, i): v for i, v in enumerate(normal)})
        values[rm.f(k)] = regs.offsets[k] if drawn else 0
        values[rm.k(k)] = regs.ks[k] if drawn else 0
        values[rm.d0(k)] = regs.d0s[k] if drawn else 0
    values.update(_object_values(register_map, regs.objects))
    values["lam_min"] = regs.lam_min
    if register_map.colour:
        values.update(_colour_values(register_map, regs.colour))
    if register_map.footprint:
        values.update(_footprint_values(register_map, regs.colour.steps))
    values.update(timing_registers(timing))
    values["sync_high"] = int(timing.sync_high[0]) | (int(timing.sync_high[1]) << 1)
    return {name: values[name] for name, _ in register_map.fields}


def _object_values(register_map, objects):
    """The object units' registers: each object's slabs in the unit's, in order, the faces
    beyond them open; units beyond the scene's objects have every face open, and never meet."""
    units = register_map.objects
    if len(objects) > units:
        raise SceneError(f"object: the scene has {len(objects)} objects, but this processor "
                         f"has {units} object units")
    rm, values = register_map, {}
    for j, slabs in enumerate(register_map.slabs):
        obj = objects[j] if j < len(objects) else ()
        if len(obj) > slabs:
            raise SceneError(f"object[{j}]: it has {len(obj)} slabs (pairs of opposite faces, "
                             f"or single faces), but this processor's object units have "
                             f"{slabs}")
        if register_map.object_horizontal and obj and not obj[0].horizontal:
            raise SceneError(f"object[{j}]: slab 0 of this processor's object units draws "
                             f"only horizontal faces, normal (0, 1, 0), and this object has "
                             f"none; give its top or base a horizontal face")
        closed = 0
        for s in range(slabs):
            slab = obj[s] if s < len(obj) else None
            values.update({rm.slab_normal(j, s, i): slab.normal[i] if slab else 0
                           for i in range(3)})
            values[rm.f_hi(j, s)] = slab.f_hi if slab else 0
            values[rm.f_lo(j, s)] = slab.f_lo if slab else 0
            if slab:
                closed |= (slab.hi << (2 * s)) | (slab.lo << (2 * s + 1))
        values[rm.closed(j)] = closed
    return values



def _colour_values(register_map, colour):
    """The colour stage's registers; the faces of units beyond the scene's objects black."""
    values = dict(lod_offset=colour.lod_offset, haze_offset=colour.haze_offset,
                  haze_on=int(colour.haze_on), sky_scale=colour.sky_scale,
                  sky_horizon=pack_rgb(colour.sky_horizon),
                  sky_zenith=pack_rgb(colour.sky_zenith),
                  haze=pack_rgb(colour.haze))
    for j, slabs in enumerate(register_map.slabs):
        faces = colour.faces[j] if j < len(colour.faces) else ()
        for f in range(2 * slabs):
            values[register_map.face_rgb(j, f)] = pack_rgb(faces[f]) if f < len(faces) else 0
    return values


def register_writes(register_map, values, previous=None):
    """The writes [(address, data)] that load ``values`` (``register_values``' answer) into the
    shadow bank: every register, or with ``previous``, the values the bank already holds,
    only those that differ. The commit is not among them."""
    return [(addr, to_unsigned(values[name], shape.width))
            for addr, (name, shape) in enumerate(register_map.fields)
            if previous is None or previous[name] != values[name]]


def _footprint_values(register_map, steps):
    """The anisotropic filter's registers of each surface unit; units beyond the scene's
    surfaces, which nothing meets, zeros."""
    values = {}
    for k in range(register_map.surfaces):
        unit = steps[k] if k < len(steps) else (0, 0, 0, 0)
        for name, value in zip(STEP_LAYOUT.members, unit):
            values[register_map.footprint_step(k, name)] = value
    return values
