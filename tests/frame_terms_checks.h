// Checks on a frame's terms shared by tests/test_frame_terms.cpp (played frames) and
// tests/test_terms_of.cpp (the formulas): well formed, and rebuilding given positions.
#pragma once
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstddef>

#include "core/format/frame_view.h"
#include "core/runtime/frame_terms.h"

namespace motex::test {

// The bounding-box diagonal of frame-major xyz positions.
inline double diagonal(const float* p, size_t floats) {
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (size_t i = 0; i < floats; ++i) {
        lo[i % 3] = std::min(lo[i % 3], double(p[i]));
        hi[i % 3] = std::max(hi[i % 3], double(p[i]));
    }
    return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                     (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

// Count 1..4, distinct ascending frames below frame_count, non-zero weights summing to 1.
inline void check_well_formed(const FrameTerms& terms, uint32_t frame_count) {
    REQUIRE(terms.count >= 1);
    REQUIRE(terms.count <= FrameTerms::kMax);
    double sum = 0;
    for (int i = 0; i < terms.count; ++i) {
        const FrameTerm& t = terms.term[size_t(i)];
        REQUIRE(t.frame < frame_count);
        if (i > 0) REQUIRE(terms.term[size_t(i) - 1].frame < t.frame);
        CHECK(t.weight != 0.0f);
        CHECK(std::isfinite(t.weight));
        sum += t.weight;
    }
    CHECK(std::fabs(sum - 1.0) <= 1e-5);
}

// The largest |sum of weight x source - positions| over all coordinates, in double.
inline double rebuild_error(const FrameView& src, const FrameTerms& terms, const float* positions) {
    double worst = 0;
    for (size_t i = 0; i < src.floats_per_frame(); ++i) {
        double s = 0;
        for (const FrameTerm& t : terms) s += double(t.weight) * double(src.frame(t.frame)[i]);
        worst = std::max(worst, std::fabs(s - double(positions[i])));
    }
    return worst;
}

}   // namespace motex::test
