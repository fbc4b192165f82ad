// The Verilator harness of sim/simulation/verilator_backend.py: replays a host program on the
// verilated processor and writes its packed `out` of every cycle as raw little-endian uint64
// words.
//
//   Vcpproc PROGRAM OUTPUT [TRACE FIRST LAST HALF_PERIOD_PS]
//
// PROGRAM is little-endian uint64: n_writes, n_runs, n_resets, cycles, then n_writes triples
// (cycle, address, data) in cycle order, then n_runs pairs (cycle, level) of the run input's
// changes in cycle order (run is low before the first), then the n_resets cycles in which rst
// is high, in order. OUTPUT receives cycles x words uint64, words being ceil(width(out) / 64).
// With a trace build, TRACE receives the waveform of cycles FIRST to LAST.
//
// The semantics are those of sim/simulation/amaranth_backend.py: at cycle t the inputs are
// set, `out` is sampled, then the clock rises. No reset pulse starts a run: the Verilog
// declares the registers' init values as initializers, which Verilator applies before the
// first eval(), as Amaranth's simulator starts from them. Only a build with RESET has an rst
// input; every other build's Verilog wrapper ties it low, and refuses a program with resets.

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

#include "Vcpproc.h"
#include "verilated.h"

#if VM_TRACE_FST
#include "verilated_fst_c.h"
using Trace = VerilatedFstC;
#elif VM_TRACE
#include "verilated_vcd_c.h"
using Trace = VerilatedVcdC;
#endif

namespace {

// A port of up to 64 bits is one C integer; a wider one is a VlWide of 32-bit words.
template <typename T>
struct Words {
    static constexpr std::size_t count = 1;
    static void store(const T& value, std::uint64_t* dst) { dst[0] = value; }
};

template <std::size_t N>
struct Words<VlWide<N>> {
    static constexpr std::size_t count = (N + 1) / 2;
    static void store(const VlWide<N>& value, std::uint64_t* dst) {
        for (std::size_t i = 0; i < N; i += 2) {
            std::uint64_t hi = i + 1 < N ? value[i + 1] : 0;
            dst[i / 2] = static_cast<std::uint64_t>(value[i]) | hi << 32;
        }
    }
};

using Out = Words<std::remove_cv_t<std::remove_reference_t<decltype(std::declval<Vcpproc>().out)>>>;

// Cycles per write to the output file: large enough that the write costs nothing per cycle.
constexpr std::size_t CHUNK = 1 << 14;

[[noreturn]] void fail(const char* what, const char* path) {
    std::fprintf(stderr, "harness: %s %s: %s\n", what, path, std::strerror(errno));
    std::exit(2);
}

std::vector<std::uint64_t> read_program(const char* path) {
    std::FILE* f = std::fopen(path, "rb");
    if (!f) fail("cannot open", path);
    std::uint64_t header[4];
    if (std::fread(header, sizeof header, 1, f) != 1) fail("short program", path);
    std::vector<std::uint64_t> program(4 + 3 * header[0] + 2 * header[1] + header[2]);
    std::memcpy(program.data(), header, sizeof header);
    std::size_t rest = program.size() - 4;
    if (std::fread(program.data() + 4, sizeof(std::uint64_t), rest, f) != rest) {
        fail("short program", path);
    }
    std::fclose(f);
    return program;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3 && argc != 7) {
        std::fprintf(stderr, "usage: %s PROGRAM OUTPUT [TRACE FIRST LAST HALF_PERIOD_PS]\n",
                     argv[0]);
        return 2;
    }
    const std::vector<std::uint64_t> program = read_program(argv[1]);
    const std::uint64_t n_writes = program[0], n_runs = program[1], n_resets = program[2];
    const std::uint64_t cycles = program[3];
    const std::uint64_t* writes = program.data() + 4;
    const std::uint64_t* runs = writes + 3 * n_writes;
#ifdef RESET
    const std::uint64_t* reset = runs + 2 * n_runs;
    const std::uint64_t* const resets_end = reset + n_resets;
#else
    if (n_resets != 0) {
        std::fprintf(stderr, "harness: built with rst tied low\n");
        return 2;
    }
#endif

    std::FILE* out = std::fopen(argv[2], "wb");
    if (!out) fail("cannot create", argv[2]);

    auto context = std::make_unique<VerilatedContext>();
#if VM_TRACE
    std::uint64_t first = 0, last = 0, half = 0;
    std::unique_ptr<Trace> trace;
    if (argc == 7) {
        first = std::strtoull(argv[4], nullptr, 10);
        last = std::strtoull(argv[5], nullptr, 10);
        half = std::strtoull(argv[6], nullptr, 10);
        context->traceEverOn(true);
    }
#else
    if (argc == 7) {
        std::fprintf(stderr, "harness: built without tracing\n");
        return 2;
    }
#endif
    auto top = std::make_unique<Vcpproc>(context.get());
#if VM_TRACE
    if (argc == 7) {
        trace = std::make_unique<Trace>();
        top->trace(trace.get(), 99);
    }
#endif

    top->clk = 0;
#ifdef SERIAL_RX
    // A processor behind its serial bridge: each write sets the rx pin to its data's bit 0
    // from its cycle on; the line idles high.
    top->rx = 1;
#else
    top->reg_we = 0;
    top->reg_addr = 0;
    top->reg_data = 0;
#endif
    top->run = 0;

    std::vector<std::uint64_t> buffer(CHUNK * Out::count);
    std::size_t filled = 0;
    std::uint64_t w = 0, r = 0;
    for (std::uint64_t t = 0; t < cycles; ++t) {
#ifdef SERIAL_RX
        for (; w < n_writes && writes[3 * w] == t; ++w) top->rx = writes[3 * w + 2] & 1;
#else
        // Several writes in one cycle: the last one wins, as in the Amaranth backend.
        bool write = false;
        for (; w < n_writes && writes[3 * w] == t; ++w) {
            top->reg_addr = writes[3 * w + 1];
            top->reg_data = writes[3 * w + 2];
            write = true;
        }
        top->reg_we = write;
#endif
        for (; r < n_runs && runs[2 * r] == t; ++r) top->run = runs[2 * r + 1] != 0;
#ifdef RESET
        top->rst = reset != resets_end && *reset == t;
        reset += top->rst;
#endif
        top->clk = 0;
        top->eval();
        Out::store(top->out, &buffer[filled * Out::count]);
        if (++filled == CHUNK) {
            if (std::fwrite(buffer.data(), sizeof(std::uint64_t), buffer.size(), out) !=
                buffer.size()) {
                fail("cannot write", argv[2]);
            }
            filled = 0;
        }
#if VM_TRACE
        if (trace && t == first) trace->open(argv[3]);
        if (trace && trace->isOpen()) trace->dump(2 * half * t);
#endif
        top->clk = 1;
        top->eval();
#if VM_TRACE
        if (trace && trace->isOpen()) {
            trace->dump(2 * half * t + half);
            if (t == last) trace->close();
        }
#endif
    }
    std::size_t rest = filled * Out::count;
    if (std::fwrite(buffer.data(), sizeof(std::uint64_t), rest, out) != rest ||
        std::fclose(out) != 0) {
        fail("cannot write", argv[2]);
    }
#if VM_TRACE
    if (trace && trace->isOpen()) trace->close();
#endif
    top->final();
    return 0;
}
