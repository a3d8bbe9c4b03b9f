// The body of GET /v1/textures/{id}/basis (proto/STREAM.md "The basis"): a stream of every
// source frame f as a FRAME with index f and source_frame f, its payload a Draco point cloud,
// then END complete. Laid out once (offsets per frame), written from any byte offset without
// copying the frames: `stored` payloads are the texture's own FDRC buffers in its mmap,
// `exact` ones the lossless float32 buffers an Entry computes once per version (ExactBasis).
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/runtime/motion_texture.h"

namespace motex::server {

// Every source frame as lossless float32 Draco (no quantization): decoded, it is the
// texture's positions bit for bit.
struct ExactBasis {
    std::vector<std::vector<uint8_t>> frames;
    uint64_t bytes = 0;
};
ExactBasis encode_exact_basis(const MotionTexture& tex);

class BasisBody {
public:
    using Payload = std::function<std::span<const uint8_t>(uint32_t frame)>;
    // `keep` holds whatever the payloads point into (texture, exact basis) while the body lives.
    BasisBody(std::string hello_json, uint32_t frames, Payload payload, std::shared_ptr<const void> keep);

    uint64_t size() const { return offsets_.back() + tail_.size(); }
    // Writes bytes [offset, offset + length) through `out`; false as soon as `out` fails.
    bool write(uint64_t offset, uint64_t length, const std::function<bool(const uint8_t*, size_t)>& out) const;

private:
    std::string head_;                // preamble + HELLO
    std::string tail_;                // END
    std::vector<uint64_t> offsets_;   // offsets_[f]: where frame f's message starts; back(): the END
    Payload payload_;
    std::shared_ptr<const void> keep_;
};

}   // namespace motex::server
