// compute_cost_matrix: the optimized O(frames^2 x vertices) loop of a build.
// Same definition as reference_cost_matrix (see the top of cost_matrix.h), organised for speed:
//
//  * Layout. The per-vertex inputs of a frame - position, unit velocity, acceleration
//    (9 floats) - are stored structure-of-arrays, 64-byte aligned, the vertex count padded to a
//    multiple of 16 with zeros (padding contributes nothing to any term). Vertices are cut into
//    chunks of kChunk = 256: [chunk][frame][component][vertex in chunk], so the part of a block
//    of frames that one chunk needs is one contiguous run.
//    The velocity itself is not stored: for a moving vertex sign(dot(v, d)) == sign(dot(u, d)),
//    and u == 0 for a vertex that does not move, so it is never counted as reversing.
//  * Phases. The whole clip is never copied: work proceeds in phases of a few chunks (~8 MB of
//    SoA for all frames, L3-sized). While the tiles of phase p run, phase p+1 is being built
//    into the second of two buffers. Accumulators of every tile persist across phases.
//  * Symmetry. Only pairs i < j are computed; P, U, A are mirrored and R_ij / R_ji both come
//    from the same pass (dot(u_i, d) < 0 and dot(u_j, d) > 0 with d = x_j - x_i).
//  * Tiling. Work unit = tile of kBlock x kBlock frames (upper triangle) x one phase. Within a
//    tile the chunks are the outer loop, so both blocks' data for a chunk (2 x 32 x 9 KB) stays
//    in L2 while all pairs of the tile use it. Inner kernel: four frames j (held in L1) against
//    each frame i of the block, i's data loaded once per vector for the four pairs.
//  * Vectorization: explicit AVX-512 (compare masks + popcount for the reversal counts), AVX2,
//    or a scalar fallback (cost_matrix_{avx512,avx2,scalar}.cpp, one kernel source:
//    cost_matrix_tiles.inl), chosen at run time (isa.h); full chunks have a compile-time length.
//  * Precision. Each lane accumulates floats over one chunk; chunk sums are added into doubles
//    per pair. Reversal counts are exact integers.
//  * Threads. std::thread workers pull work items (frames to build, tiles) from an atomic
//    counter; a std::barrier separates phases.
#include <algorithm>
#include <atomic>
#include <barrier>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <new>
#include <thread>
#include <utility>

#include "core/offline/cost_matrix.h"
#include "core/format/error.h"
#include "core/offline/cost_matrix_layout.h"
#include "core/offline/isa.h"
#include "core/offline/job_threads.h"

namespace motex {

namespace {

using namespace detail::cost;

struct FreeDeleter {
    void operator()(float* p) const { std::free(p); }
};

// Fills frame f of a phase buffer: positions, unit velocities, accelerations of the phase's
// vertices, zeros in the padding. Returns the number of moving vertices. vel/acc: scratch.
uint32_t fill_frame(const MeshSequence& seq, const Layout& l, PhaseBuffer& buf, uint32_t c1, uint32_t f,
                    float threshold, std::vector<float>& vel, std::vector<float>& acc) {
    const uint32_t v0 = std::min(l.vertices, buf.c0 * kChunk), v1 = std::min(l.vertices, c1 * kChunk);
    vel.resize(size_t(v1 - v0) * 3);
    acc.resize(size_t(v1 - v0) * 3);
    detail::frame_kinematics(seq, f, v0, v1, vel.data(), acc.data());
    const float* x = seq.frame(f);
    uint32_t moving = 0;
    for (uint32_t c = buf.c0; c < c1; ++c) {
        const uint32_t len = l.chunk_len(c);
        float* dst = buf.frame(c, f);
        float* px = dst;
        float* pu = dst + 3 * len;
        float* pa = dst + 6 * len;
        uint32_t k = 0;
        for (; k < len && c * kChunk + k < l.vertices; ++k) {
            const uint32_t v = c * kChunk + k;
            const float* xv = x + size_t(v) * 3;
            const float* vv = &vel[size_t(v - v0) * 3];
            const float* av = &acc[size_t(v - v0) * 3];
            float u[3];
            moving += detail::unit_velocity(vv, threshold, u) ? 1u : 0u;
            for (uint32_t d = 0; d < 3; ++d) {
                px[d * len + k] = xv[d];
                pu[d * len + k] = u[d];
                pa[d * len + k] = av[d];
            }
        }
        for (; k < len; ++k)
            for (uint32_t d = 0; d < kComp; ++d) dst[d * len + k] = 0.0f;
    }
    return moving;
}

}   // namespace

CostMatrix compute_cost_matrix(const MeshSequence& seq, const CostParams& params, int threads,
                               const ProgressFn& progress) {
    return detail::compute_cost_matrix(seq, params, threads, progress, size_t(8) << 20, best_isa());
}

CostMatrix detail::compute_cost_matrix(const MeshSequence& seq, const CostParams& params, int threads,
                                       const ProgressFn& progress, size_t phase_bytes, Isa isa) {
    if (!isa_supported(isa))
        throw std::invalid_argument(std::string("cost matrix: this CPU cannot run the ") + to_string(isa) + " kernel");
    const TileFn process_tile = isa == Isa::Avx512 ? process_tile_avx512
        : isa == Isa::Avx2                         ? process_tile_avx2
                                                   : process_tile_scalar;
    const uint32_t n = seq.frame_count;
    if (seq.positions.size() != size_t(n) * seq.floats_per_frame())
        throw InputError(seq.name, "", "position buffer size does not match frames x vertices");
    CostMatrix out;
    out.n = n;
    out.values.assign(size_t(n) * n, 0.0f);
    const double total_pairs = double(n) * (double(n) - 1) / 2;
    if (progress && !progress("cost matrix", 0, total_pairs)) throw Cancelled();
    if (n < 2 || seq.vertex_count == 0) {
        if (progress && !progress("cost matrix", total_pairs, total_pairs)) throw Cancelled();
        return out;
    }
    if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));

    // Tiles of the upper triangle, each with its accumulators (kept across phases).
    const uint32_t blocks = (n + kBlock - 1) / kBlock;
    std::vector<std::pair<uint32_t, uint32_t>> tiles;
    tiles.reserve(size_t(blocks) * (blocks + 1) / 2);
    for (uint32_t bi = 0; bi < blocks; ++bi)
        for (uint32_t bj = bi; bj < blocks; ++bj) tiles.emplace_back(bi, bj);
    threads = std::min<int>(threads, int(std::max<size_t>(1, std::min<size_t>(tiles.size() * 4, n))));
    std::vector<PairAcc> accs(tiles.size() * kBlock * kBlock);
    auto tile_pairs = [&](size_t t) {
        const auto [bi, bj] = tiles[t];
        const uint64_t rows = std::min(n, bi * kBlock + kBlock) - bi * kBlock;
        const uint64_t cols = std::min(n, bj * kBlock + kBlock) - bj * kBlock;
        return bi == bj ? rows * (rows - 1) / 2 : rows * cols;
    };

    // Work in phases of a few vertex chunks: only two phase buffers (~8 MB each) exist at a time,
    // never the whole clip's structure-of-arrays (which would be 36 bytes per vertex and frame).
    Layout l;
    l.n = n;
    l.vertices = seq.vertex_count;
    l.padded = (seq.vertex_count + kPad - 1) / kPad * kPad;
    l.chunks = (l.padded + kChunk - 1) / kChunk;
    l.per_phase = uint32_t(std::clamp<size_t>(phase_bytes / (l.chunk_floats() * sizeof(float)), 1, l.chunks));
    l.phases = (l.chunks + l.per_phase - 1) / l.per_phase;
    const size_t buffer_floats = l.chunk_floats() * l.per_phase;
    std::unique_ptr<float[], FreeDeleter> storage(
        static_cast<float*>(std::aligned_alloc(64, 2 * buffer_floats * sizeof(float))));
    if (!storage) throw std::bad_alloc();
    PhaseBuffer buffers[2] = {{&l, storage.get(), 0}, {&l, storage.get() + buffer_floats, 0}};
    std::vector<uint32_t> moving(n, 0);   // per frame, summed over phases

    // The step: per-frame sums in parallel, added in frame order (same bits as kinematic_step).
    std::vector<double> sums(n - 1);
    float step = 1;   // set when the sums are in

    std::atomic<size_t> next{0};
    JobThreads job(threads);
    std::mutex mutex;   // progress

    // Phase k (0..phases+1): step 0: step sums; then phase k builds chunk phase k-1 (if any)
    // into buffers[(k-1) % 2] while the tiles of phase k-2 run on buffers[k % 2]. Work items
    // come from one atomic counter; a barrier separates the steps.
    constexpr uint32_t kFramesPerItem = 4;
    const size_t build_items = (n + kFramesPerItem - 1) / kFramesPerItem;
    const uint64_t total_units = uint64_t(total_pairs) * l.vertices;
    uint64_t done_units = 0, reported_units = 0;
    const uint64_t report_every = std::max<uint64_t>(1, total_units / 400);
    float threshold = 0, thr2 = 0;
    double s2 = 1;
    const double nv = double(seq.vertex_count);
    const double wp = params.position_weight, wu = params.velocity_weight, wa = params.acceleration_weight,
                 wr = params.reversal_weight, share = params.reversal_share;
    auto reversal = [&](uint32_t against, uint32_t f) {
        const double r = moving[f] ? double(against) / double(moving[f]) : 0.0;
        return r > share ? wr * r : 0.0;
    };
    uint32_t step_index = 0;   // advanced by the barrier's completion
    const uint32_t steps = l.phases + 2;
    auto on_step_done = [&]() noexcept {
        if (step_index == 0) {
            double sum = 0;
            for (double x : sums) sum += x;
            step = detail::step_from_sum(seq, sum);
            threshold = params.moving_threshold * step;
            thr2 = threshold * threshold;
            s2 = double(step) * double(step);
        }
        if (step_index < l.phases) buffers[step_index % 2].c0 = l.phase_begin(step_index);   // built next
        ++step_index;
        next = 0;
    };
    std::barrier sync(std::ptrdiff_t(job.count()), on_step_done);

    auto worker = [&]() {
        std::vector<float> vel, acc;
        for (uint32_t k = 0; k < steps; ++k) {
            const bool build = k >= 1 && k <= l.phases, compute = k >= 2;
            const size_t builds = k == 0 ? size_t(n - 1) : (build ? build_items : 0);
            const size_t items = builds + (compute ? tiles.size() : 0);
            for (size_t item; !job.stopped() && (item = next.fetch_add(1)) < items;) {
                try {
                    if (k == 0) {
                        sums[item] = detail::step_sum(seq, uint32_t(item));
                    } else if (item < builds) {
                        const uint32_t p = k - 1;
                        PhaseBuffer& buf = buffers[p % 2];
                        for (uint32_t f = uint32_t(item) * kFramesPerItem;
                             f < std::min(n, uint32_t(item + 1) * kFramesPerItem); ++f)
                            moving[f] += fill_frame(seq, l, buf, l.phase_end(p), f, threshold, vel, acc);
                    } else {
                        const uint32_t p = k - 2;
                        const size_t t = item - builds;
                        PairAcc* a = accs.data() + t * kBlock * kBlock;
                        process_tile(buffers[p % 2], l.phase_end(p), tiles[t].first, tiles[t].second, thr2, a);
                        if (p + 1 == l.phases) {   // last phase: write the costs
                            const auto [bi, bj] = tiles[t];
                            const uint32_t i0 = bi * kBlock, i1 = std::min(n, i0 + kBlock);
                            const uint32_t j0 = bj * kBlock, j1 = std::min(n, j0 + kBlock);
                            for (uint32_t i = i0; i < i1; ++i)
                                for (uint32_t j = std::max(j0, i + 1); j < j1; ++j) {
                                    const PairAcc& r = a[size_t(i - i0) * kBlock + (j - j0)];
                                    const double base = wp * (r.p / nv / s2) + wu * double(r.u) + wa * (r.a / nv / s2);
                                    out.values[size_t(i) * n + j] = float(base + reversal(r.against_ij, i));
                                    out.values[size_t(j) * n + i] = float(base + reversal(r.against_ji, j));
                                }
                        }
                        if (progress) {
                            std::lock_guard<std::mutex> lock(mutex);
                            done_units += tile_pairs(t) * l.phase_vertices(p);
                            if (!job.stopped() &&
                                (done_units - reported_units >= report_every || done_units == total_units)) {
                                reported_units = done_units;
                                const double done = done_units == total_units ? total_pairs : double(done_units) / nv;
                                if (!progress("cost matrix", done, total_pairs)) job.cancel();
                            }
                        }
                    }
                } catch (...) {
                    job.fail(std::current_exception());
                }
            }
            sync.arrive_and_wait();
        }
    };
    job.run(worker);
    return out;
}

}   // namespace motex
