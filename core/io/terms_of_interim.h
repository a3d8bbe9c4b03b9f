// INTERIM (w-glb, issue 12): `terms_of` as the spec declares it in core/frame_terms.h,
// until w-core's core/frame_terms.cpp lands. The integrator deletes this header and its .cpp
// and includes core/frame_terms.h instead (a duplicate definition at link time says when).
#pragma once
#include <cstddef>   // before core/frame_terms.h, which uses size_t without including it
#include <cstdint>

#include "core/frame_terms.h"
#include "core/transition.h"

namespace motex {

// Step `step` (1 .. t.steps - 1) of `t` on a texture of `frame_count` source frames, as at
// most four weighted source frames (equal frames merged, zero weights dropped, ascending).
FrameTerms terms_of(uint32_t frame_count, const Transition& t, uint16_t step);

}  // namespace motex
