#include "server/frame_weights.h"

#include <algorithm>
#include <stdexcept>

namespace motex::server {

proto::WeightTerms wire_terms(const PlayedFrame& f, uint32_t frame_count) {
    const FrameTerms& terms = f.terms;
    // The player fills terms for every frame it returns (core/runtime/player.cpp).
    if (terms.count == 0 || terms.count > FrameTerms::kMax) throw std::logic_error("a played frame without terms");
    proto::WeightTerms out;
    out.count = terms.count;
    for (int i = 0; i < terms.count; ++i) {
        if (terms.term[size_t(i)].frame >= frame_count) throw std::logic_error("a frame term past the texture");
        out.term[i] = {terms.term[size_t(i)].frame, terms.term[size_t(i)].weight};
    }
    return out;
}

}   // namespace motex::server
