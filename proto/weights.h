// The FRAME payload of encoding=weights (proto/STREAM.md "Frame encodings"): a frame as at most
// 4 (source frame, weight) terms of the basis, <= 36 bytes whatever the vertex count.
#pragma once
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>

#include "core/format/frame_terms.h"
#include "proto/stream.h"

namespace motex::proto {

// ---- weights payload (encoding=weights) ---------------------------------------------------
//   u8 count (1..4), u8[3] reserved 0, count x {u32 source_frame, f32 weight}

// The payload is a FrameTerms (core/format/frame_terms.h), the player's own type: written and
// read field for field, no conversion between them.
inline constexpr size_t kWeightsHeaderSize = 4;
inline constexpr size_t kWeightTermSize = 8;
inline constexpr size_t kMaxWeightsPayload = kWeightsHeaderSize + FrameTerms::kMax * kWeightTermSize;   // 36

inline size_t weights_payload_size(const FrameTerms& t) { return kWeightsHeaderSize + t.count * kWeightTermSize; }

// Writes the payload (weights_payload_size(t) bytes, at most kMaxWeightsPayload); returns its size.
inline size_t write_weights_payload(uint8_t* out, const FrameTerms& t) {
    if (t.count < 1 || t.count > FrameTerms::kMax) throw StreamError("motex stream: a weights frame has 1..4 terms");
    out[0] = t.count;
    out[1] = out[2] = out[3] = 0;
    for (int i = 0; i < t.count; ++i) {
        uint8_t* p = out + kWeightsHeaderSize + size_t(i) * kWeightTermSize;
        uint32_t bits;
        std::memcpy(&bits, &t.term[size_t(i)].weight, 4);
        le::put32(p, t.term[size_t(i)].frame);
        le::put32(p + 4, bits);
    }
    return weights_payload_size(t);
}

// The FRAME payload after the 28-byte header. Throws StreamError if its length does not match
// its count, the count is not 1..4 or a weight is not finite.
inline FrameTerms parse_weights(std::span<const uint8_t> payload) {
    if (payload.size() < kWeightsHeaderSize) throw StreamError("motex stream: weights payload shorter than 4 bytes");
    FrameTerms t;
    const uint8_t n = payload[0];
    if (n < 1 || n > FrameTerms::kMax)
        throw StreamError("motex stream: weights payload has " + std::to_string(n) + " terms (1..4)");
    if (payload.size() != kWeightsHeaderSize + n * kWeightTermSize)
        throw StreamError("motex stream: weights payload of " + std::to_string(payload.size()) + " bytes for " +
                          std::to_string(n) + " terms");
    t.count = n;
    for (int i = 0; i < n; ++i) {
        const uint8_t* p = payload.data() + kWeightsHeaderSize + size_t(i) * kWeightTermSize;
        t.term[size_t(i)].frame = le::get32(p);
        const uint32_t bits = le::get32(p + 4);
        std::memcpy(&t.term[size_t(i)].weight, &bits, 4);
        if (!std::isfinite(t.term[size_t(i)].weight))
            throw StreamError("motex stream: weights payload has a non-finite weight");
    }
    return t;
}

// A FRAME whose payload is the frame's terms (sets kFlagWeights).
template <ByteBuffer Buf>
inline void append_weights_frame(Buf& buf, FrameHeader h, const FrameTerms& t) {
    h.flags |= kFlagWeights;
    uint8_t payload[kMaxWeightsPayload];
    const size_t n = write_weights_payload(payload, t);
    write_frame_prefix(detail::grow(buf, kFramePrefixSize), h, n);
    detail::append_bytes(buf, payload, n);
}

}   // namespace motex::proto
