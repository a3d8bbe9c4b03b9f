// A played frame's terms as the weights FRAME payload (encoding=weights, proto/STREAM.md):
// copied from PlayedFrame::terms, which the player fills (core/runtime/frame_terms.h). O(1) per frame.
#pragma once
#include <cstdint>

#include "core/runtime/player.h"
#include "proto/weights.h"

namespace motex::server {

// `frame_count`: the texture's source frames (a term past it is a bug: logic_error).
proto::WeightTerms wire_terms(const PlayedFrame& f, uint32_t frame_count);

}   // namespace motex::server
