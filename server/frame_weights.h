// A played frame's terms as the weights FRAME payload (encoding=weights, proto/STREAM.md):
// copied from PlayedFrame::terms, which the player fills (core/frame_terms.h). O(1) per frame.
#pragma once
#include <cstdint>

#include "core/player.h"
#include "proto/weights.h"

namespace motex::server {

// `frame_count`: the texture's source frames (the spline tangents at the last frame).
proto::WeightTerms wire_terms(const PlayedFrame& f, uint32_t frame_count);

// TODO(w-core): remove. The terms of step `step` of `t` by issue 12's formulas, for players that
// do not fill PlayedFrame::terms yet (core's terms_of replaces it).
FrameTerms fallback_terms(uint32_t frame_count, const Transition& t, uint16_t step);

}  // namespace motex::server
