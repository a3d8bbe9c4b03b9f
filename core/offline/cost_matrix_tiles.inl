// The cost-matrix tile kernel, written once for every instruction set: included by
// cost_matrix_scalar.cpp, cost_matrix_avx2.cpp and cost_matrix_avx512.cpp inside their own
// namespace, after they define `Simd` (the vector type and its operations) and, for the vector
// ones, inside MOTEX_TARGET_PUSH (core/offline/target_region.h). No include guard: one copy each.
// Needs core/offline/cost_matrix_layout.h and <bit> included before.

// ---- kernel: frame i against G frames j over one chunk ----------------------------------------
// LEN: chunk length known at compile time (full chunks: component offsets become immediates),
// or 0 for the runtime `len` of the last chunk. Reversal counts are packed per chunk:
// low 16 bits R_ij, high 16 bits R_ji (a chunk has <= 256 vertices).
template <int G, uint32_t LEN>
inline void kernel(const float* fi, const float* const* fj, uint32_t len_rt, float thr2, PairAcc* const* acc) {
    using S = Simd;
    using F = S::F;
    const uint32_t len = LEN ? LEN : len_rt;
    const F thr = S::set1(thr2);
    F ps[G], as[G], um[G];
    uint32_t cnt[G];
    const float* q[G];
    for (int g = 0; g < G; ++g) {
        ps[g] = as[g] = um[g] = S::zero();
        cnt[g] = 0;
        q[g] = fj[g];
    }
    for (uint32_t v = 0; v < len; v += S::W) {
        const float* a = fi + v;
        const F xi = S::load(a), yi = S::load(a + len), zi = S::load(a + 2 * len);
        const F uxi = S::load(a + 3 * len), uyi = S::load(a + 4 * len), uzi = S::load(a + 5 * len);
        const F axi = S::load(a + 6 * len), ayi = S::load(a + 7 * len), azi = S::load(a + 8 * len);
        for (int g = 0; g < G; ++g) {
            const float* b = q[g] + v;
            const F dx = S::sub(S::load(b), xi), dy = S::sub(S::load(b + len), yi),
                    dz = S::sub(S::load(b + 2 * len), zi);
            const F p = S::fmadd(dz, dz, S::fmadd(dy, dy, S::mul(dx, dx)));
            ps[g] = S::add(ps[g], p);
            const auto valid = S::gt(p, thr);
            const F uxj = S::load(b + 3 * len), uyj = S::load(b + 4 * len), uzj = S::load(b + 5 * len);
            const F di = S::fmadd(uzi, dz, S::fmadd(uyi, dy, S::mul(uxi, dx)));
            const F dj = S::fmadd(uzj, dz, S::fmadd(uyj, dy, S::mul(uxj, dx)));
            cnt[g] += S::count_lt0(valid, di) + (S::count_gt0(valid, dj) << 16);
            const F ex = S::sub(uxi, uxj), ey = S::sub(uyi, uyj), ez = S::sub(uzi, uzj);
            um[g] = S::max(um[g], S::fmadd(ez, ez, S::fmadd(ey, ey, S::mul(ex, ex))));
            const F bx = S::sub(axi, S::load(b + 6 * len)), by = S::sub(ayi, S::load(b + 7 * len)),
                    bz = S::sub(azi, S::load(b + 8 * len));
            as[g] = S::add(as[g], S::fmadd(bz, bz, S::fmadd(by, by, S::mul(bx, bx))));
        }
    }
    for (int g = 0; g < G; ++g) {
        PairAcc& r = *acc[g];
        r.p += double(S::hsum(ps[g]));
        r.a += double(S::hsum(as[g]));
        r.u = std::max(r.u, S::hmax(um[g]));
        r.against_ij += cnt[g] & 0xffffu;
        r.against_ji += cnt[g] >> 16;
    }
}

template <uint32_t LEN>
void chunk_pairs(const PhaseBuffer& s, uint32_t c, uint32_t i0, uint32_t i1, uint32_t j0, uint32_t j1, float thr2,
                 PairAcc* acc) {
    static_assert(kChunk <= 256, "packed reversal counts need <= 256 vertices per chunk");
    const uint32_t len = s.layout->chunk_len(c);
    const float* fj[kGroup];
    PairAcc* pa[kGroup];
    // Groups of kGroup frames j stay in L1 while the frames i stream past them.
    uint32_t jg = j0;
    for (; jg < j1; jg += kGroup) {
        const uint32_t gn = std::min(kGroup, j1 - jg);
        for (uint32_t g = 0; g < gn; ++g) fj[g] = s.frame(c, jg + g);
        for (uint32_t i = i0; i < i1 && i + 1 < jg + gn; ++i) {
            const float* fi = s.frame(c, i);
            PairAcc* row = acc + size_t(i - i0) * kBlock + (jg - j0);
            if (gn == kGroup && i < jg) {
                for (uint32_t g = 0; g < kGroup; ++g) pa[g] = row + g;
                kernel<int(kGroup), LEN>(fi, fj, len, thr2, pa);
            } else {
                for (uint32_t g = 0; g < gn; ++g)
                    if (jg + g > i) {
                        PairAcc* one = row + g;
                        kernel<1, LEN>(fi, fj + g, len, thr2, &one);
                    }
            }
        }
    }
}

// Chunks outermost: both blocks' data for one chunk
// (2 x 32 frames x 9 KB) stays in L2 while every pair of the tile uses it.
void process_tile(const PhaseBuffer& buf, uint32_t c1, uint32_t bi, uint32_t bj, float thr2, PairAcc* acc) {
    const Layout& l = *buf.layout;
    const uint32_t i0 = bi * kBlock, i1 = std::min(l.n, i0 + kBlock);
    const uint32_t j0 = bj * kBlock, j1 = std::min(l.n, j0 + kBlock);
    for (uint32_t c = buf.c0; c < c1; ++c) {
        if (l.chunk_len(c) == kChunk)
            chunk_pairs<kChunk>(buf, c, i0, i1, j0, j1, thr2, acc);
        else
            chunk_pairs<0>(buf, c, i0, i1, j0, j1, thr2, acc);
    }
}
