// The data layout of compute_cost_matrix (core/offline/cost_matrix.cpp, whose header comment
// explains it) and its tile kernels, one per instruction set: cost_matrix_scalar.cpp,
// cost_matrix_avx2.cpp and cost_matrix_avx512.cpp each compile core/offline/cost_matrix_tiles.inl
// for their ISA; cost_matrix.cpp picks one at run time (best_cost_kernel).
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <utility>

namespace motex::detail::cost {

constexpr uint32_t kPad = 16;      // vertex padding (one AVX-512 vector of floats)
constexpr uint32_t kChunk = 256;   // vertices per chunk (multiple of kPad)
constexpr uint32_t kBlock = 32;    // frames per tile side
constexpr uint32_t kComp = 9;      // x y z ux uy uz ax ay az
constexpr uint32_t kGroup = 4;     // frames j per kernel call

// Geometry of the structure-of-arrays data. Vertices are padded to a multiple of kPad and cut
// into chunks of kChunk (the last one may be shorter); a phase covers `per_phase` consecutive
// chunks. A phase buffer holds, for those chunks, [chunk][frame][component][vertex in chunk].
struct Layout {
    uint32_t n = 0, vertices = 0, padded = 0, chunks = 0, per_phase = 1, phases = 0;
    uint32_t chunk_len(uint32_t c) const { return std::min(kChunk, padded - c * kChunk); }
    size_t chunk_floats() const { return size_t(n) * kComp * kChunk; }
    uint32_t phase_begin(uint32_t p) const { return p * per_phase; }
    uint32_t phase_end(uint32_t p) const { return std::min(chunks, (p + 1) * per_phase); }
    // Real (unpadded) vertices of phase p.
    uint32_t phase_vertices(uint32_t p) const {
        return std::min(vertices, phase_end(p) * kChunk) - std::min(vertices, phase_begin(p) * kChunk);
    }
};

struct PhaseBuffer {
    const Layout* layout = nullptr;
    float* data = nullptr;
    uint32_t c0 = 0;   // first chunk held
    const float* frame(uint32_t c, uint32_t f) const {
        return data + size_t(c - c0) * layout->chunk_floats() + size_t(f) * kComp * layout->chunk_len(c);
    }
    float* frame(uint32_t c, uint32_t f) { return const_cast<float*>(std::as_const(*this).frame(c, f)); }
};

// Per-pair accumulators.
struct PairAcc {
    double p = 0, a = 0;
    float u = 0;
    uint32_t against_ij = 0, against_ji = 0;
};

// All pairs i < j of tile (bi, bj) over the chunks [buf.c0, c1), accumulated into
// acc[(i - i0) * kBlock + (j - j0)]. Each is the same code for another instruction set.
using TileFn = void (*)(const PhaseBuffer& buf, uint32_t c1, uint32_t bi, uint32_t bj, float thr2, PairAcc* acc);
void process_tile_scalar(const PhaseBuffer&, uint32_t, uint32_t, uint32_t, float, PairAcc*);
void process_tile_avx2(const PhaseBuffer&, uint32_t, uint32_t, uint32_t, float, PairAcc*);     // x86: AVX2 + FMA
void process_tile_avx512(const PhaseBuffer&, uint32_t, uint32_t, uint32_t, float, PairAcc*);   // x86: AVX-512F

}   // namespace motex::detail::cost
