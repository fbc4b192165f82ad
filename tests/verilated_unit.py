"""Driving a pipelined component in Verilator, for tests of millions of cycles: one input
record per clock in, one output record per clock out, ``latency`` cycles later.

:class:`VerilatedUnit` converts the component to Verilog, writes a C++ harness for its ports
and builds both with ``verilator-cli`` into ``build/tests/verilated/<key>/``, the key a hash of
the Verilog, the harness, the flags and Verilator's version, so that a rerun of an unchanged
unit does not rebuild. The harness reads input records from its standard input and writes
output records to its standard output. A record is packed, one little-endian unsigned field
per port, of the smallest of 1, 2, 4 or 8 bytes that holds it: so a port is at most 64 bits
wide, and a signed port travels as its two's-complement bits.
"""

import hashlib
import subprocess
from importlib import metadata
from pathlib import Path

import numpy as np
from amaranth.back import verilog
from amaranth.hdl import Value
from amaranth.lib import wiring

from hdl.platform import Family
from sim.simulation.verilator_backend import MAKE_VARIABLES, MODELS, cached_build


__all__ = ["BUILD_ROOT", "VerilatedUnit"]

BUILD_ROOT = Path(__file__).resolve().parent.parent / "build" / "tests" / "verilated"
TOP = "unit"
#: Compiled as the processor is (``cached_build``); ``-Wno-fatal`` for Amaranth's WIDTHEXPAND
#: warnings.
FLAGS = ("--cc", "--exe", "-O3", "-Wno-fatal", "--top-module", TOP, "--prefix", f"V{TOP}")

HARNESS = """\
// The harness of one component, written by tests/verilated_unit.py.
// usage: V{top} N LATENCY
//   N input records on stdin, N output records on stdout, each sampled LATENCY cycles after
//   its input.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include "V{top}.h"
#include "verilated.h"

static const size_t IN_BYTES = {in_bytes}, OUT_BYTES = {out_bytes};

static void set_record(V{top} &u, const unsigned char *r) {{
    uint64_t v;
{set_record}
}}

static void get_record(const V{top} &u, unsigned char *r) {{
    uint64_t v;
{get_record}
}}

int main(int argc, char **argv) {{
    if (argc != 3) {{
        fprintf(stderr, "usage: %s N LATENCY\\n", argv[0]);
        return 2;
    }}
    const uint64_t n = strtoull(argv[1], 0, 10), latency = strtoull(argv[2], 0, 10);
    static char buffer[1 << 20];
    setvbuf(stdout, buffer, _IOFBF, sizeof buffer);
    VerilatedContext context;
    V{top} u{{&context}};
    unsigned char in[IN_BYTES], out[OUT_BYTES];
    u.rst = 0;
    u.clk = 0;
    for (uint64_t t = 0; t < n + latency; t++) {{
        if (t < n) {{
            if (fread(in, 1, IN_BYTES, stdin) != IN_BYTES) {{
                fprintf(stderr, "input ends at record %llu of %llu\\n",
                        (unsigned long long)t, (unsigned long long)n);
                return 1;
            }}
            set_record(u, in);
        }}
        u.eval();
        if (t >= latency) {{
            get_record(u, out);
            fwrite(out, 1, OUT_BYTES, stdout);
        }}
        u.clk = 1;
        u.eval();
        u.clk = 0;
    }}
    u.final();
    return fflush(stdout) != 0;
}}
"""


def _field_bytes(width):
    return next(size for size in (1, 2, 4, 8) if width <= 8 * size)


def _ports(component):
    """{name: width} of the inputs and of the outputs of a flat signature."""
    ports = {wiring.In: {}, wiring.Out: {}}
    for path, member, value in component.signature.flatten(component):
        width = len(Value.cast(value))
        if len(path) != 1 or not 1 <= width <= 64:
            raise ValueError(f"port {'.'.join(map(str, path))!r} of {width} bits: only flat "
                             f"ports of 1 to 64 bits can be verilated")
        ports[member.flow][path[0]] = width
    return ports[wiring.In], ports[wiring.Out]


def _record(ports):
    """The packed dtype of a record of ``ports``, and its fields' (name, mask, offset, size)."""
    dtype = np.dtype([(name, f"<u{_field_bytes(width)}") for name, width in ports.items()])
    return dtype, [(name, (1 << width) - 1, dtype.fields[name][1], _field_bytes(width))
                   for name, width in ports.items()]


def _harness(inputs, outputs):
    in_dtype, in_fields = _record(inputs)
    out_dtype, out_fields = _record(outputs)
    set_record = [f"    v = 0; memcpy(&v, r + {offset}, {size}); u.{name} = v & {mask}ULL;"
                  for name, mask, offset, size in in_fields]
    get_record = [f"    v = u.{name}; memcpy(r + {offset}, &v, {size});"
                  for name, mask, offset, size in out_fields]
    return HARNESS.format(top=TOP, in_bytes=in_dtype.itemsize, out_bytes=out_dtype.itemsize,
                          set_record="\n".join(set_record), get_record="\n".join(get_record))


class VerilatedUnit:
    """A pipelined component with a ``sync`` domain, compiled by Verilator, unless the build
    is in the cache.

    The build is ``sim.simulation.verilator_backend.cached_build``'s. A record
    of inputs is applied before a clock edge, and the outputs are sampled in the same cycle
    ``latency`` edges later (as ``tests.rtl.run_pipeline`` samples them).

    Parameters
    ----------
    component : wiring.Component
        Every member of its signature a port of 1 to 64 bits.
    family : str or None
        Elaborated for this FPGA family (``hdl.platform.Family``), its vendor primitives
        simulated by ``sim.simulation.verilator_backend.MODELS``; None, portable.

    Members
    -------
    inputs, outputs : numpy.dtype
        The records the harness reads and writes, a field per port.
    executable : Path
    built : bool
        Whether this call compiled it.

    Raises
    ------
    ValueError
        If a port is nested or wider than 64 bits.
    RuntimeError
        If Verilator or the C++ compiler fails: the message holds the end of the build log.
    """

    def __init__(self, component, family=None):
        self._in_ports, out_ports = _ports(component)
        self.inputs, self.outputs = _record(self._in_ports)[0], _record(out_ports)[0]
        text = verilog.convert(component, name=TOP,
                               platform=None if family is None else Family(family))
        harness = _harness(self._in_ports, out_ports)
        models = {model.name: model.read_text() for model in MODELS.get(family, ())}
        key = hashlib.sha256("\0".join([text, harness, *models.values(),
                                        " ".join(FLAGS + MAKE_VARIABLES),
                                        metadata.version("verilator")]).encode()).hexdigest()
        self.executable, self.built = cached_build(
            BUILD_ROOT, key[:20], {f"{TOP}.v": text, "harness.cpp": harness, **models}, FLAGS,
            f"V{TOP}")

    def run(self, inputs, latency):
        """The output records of ``inputs`` ({port: integers within int64}, all of one
        length), one per clock, each sampled ``latency`` cycles after its input."""
        lengths = {len(values) for values in inputs.values()}
        if set(inputs) != set(self._in_ports) or len(lengths) != 1:
            raise ValueError(f"inputs must give every port of {sorted(self._in_ports)} "
                             f"values of one length")
        n = lengths.pop()
        records = np.empty(n, dtype=self.inputs)
        for name, width in self._in_ports.items():
            bits = np.asarray(inputs[name]).astype(np.int64).view(np.uint64)
            records[name] = bits & np.uint64((1 << width) - 1)
        result = subprocess.run([self.executable, str(n), str(latency)],
                                input=records.tobytes(), capture_output=True)
        if result.returncode != 0:
            raise RuntimeError(f"{self.executable} {n} {latency} failed: "
                               f"{result.stderr.decode(errors='replace')}")
        return np.frombuffer(result.stdout, dtype=self.outputs, count=n)
