#include "server/basis_body.h"

#include <algorithm>

#include "core/format/draco_codec.h"
#include "proto/stream.h"

namespace motex::server {

ExactBasis encode_exact_basis(const MotionTexture& tex) {
    ExactBasis b;
    b.frames.reserve(tex.frame_count());
    const DracoSettings lossless{0, 5};   // quantization 0: float32 as they are
    for (uint32_t f = 0; f < tex.frame_count(); ++f) {
        b.frames.push_back(encode_frame(tex.frame(f), tex.vertex_count(), lossless));
        b.bytes += b.frames.back().size();
    }
    return b;
}

BasisBody::BasisBody(std::string hello_json, uint32_t frames, Payload payload, std::shared_ptr<const void> keep)
    : payload_(std::move(payload)), keep_(std::move(keep)) {
    proto::append_preamble(head_);
    proto::append_hello(head_, hello_json);
    proto::append_end(
        tail_,
        "{\"reason\":\"" + std::string(proto::kEndComplete) + "\",\"next_index\":" + std::to_string(frames) + "}");
    offsets_.reserve(size_t(frames) + 1);
    uint64_t at = head_.size();
    for (uint32_t f = 0; f < frames; ++f) {
        offsets_.push_back(at);
        at += proto::kFramePrefixSize + payload_(f).size();
    }
    offsets_.push_back(at);
}

bool BasisBody::write(uint64_t offset, uint64_t length, const std::function<bool(const uint8_t*, size_t)>& out) const {
    const uint64_t end = offset + length;
    // Writes the part of [at, at + n) that falls in [offset, end).
    auto piece = [&](uint64_t at, const uint8_t* p, size_t n) {
        const uint64_t lo = std::max(at, offset), hi = std::min(at + n, end);
        return lo >= hi || out(p + (lo - at), size_t(hi - lo));
    };
    if (!piece(0, reinterpret_cast<const uint8_t*>(head_.data()), head_.size())) return false;
    const uint32_t frames = uint32_t(offsets_.size() - 1);
    // The first frame that ends after `offset`.
    uint32_t f = uint32_t(std::upper_bound(offsets_.begin(), offsets_.end() - 1, offset) - offsets_.begin());
    f = f > 0 ? f - 1 : 0;
    for (; f < frames && offsets_[f] < end; ++f) {
        const std::span<const uint8_t> p = payload_(f);
        proto::FrameHeader h;
        h.index = f;
        h.source_frame = f;
        uint8_t prefix[proto::kFramePrefixSize];
        proto::write_frame_prefix(prefix, h, p.size());
        if (!piece(offsets_[f], prefix, sizeof prefix)) return false;
        if (!piece(offsets_[f] + sizeof prefix, p.data(), p.size())) return false;
    }
    return piece(offsets_.back(), reinterpret_cast<const uint8_t*>(tail_.data()), tail_.size());
}

}   // namespace motex::server
