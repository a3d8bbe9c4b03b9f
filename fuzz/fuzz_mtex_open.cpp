// .mtex open, structure-aware: the custom mutator mutates the bytes, then fixes the content
// hash (core/format/content_hash.h: XXH3-128 of everything after the 40-byte header, at offset 24) and
// the file size field, so mutations reach the structural checks instead of the hash check.
// A texture that opens is then played for a few frames (that is where a hostile TRNS or META
// record does its damage).
#include <cstring>
#include <vector>

#include "core/format/content_hash.h"
#include "core/format/error.h"
#include "core/io/gltf_weights_writer.h"
#include "core/runtime/motion_texture.h"
#include "core/offline/mtex_file.h"
#include "core/runtime/player.h"

namespace L = motex::mtex_layout;

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

static void fix_header(uint8_t* data, size_t size) {
    if (size < L::kHeaderSize) return;
    const uint64_t file_size = size;
    std::memcpy(data + 16, &file_size, 8);
    const auto h = motex::content_hash(std::span<const uint8_t>(data + L::kHeaderSize, size - L::kHeaderSize));
    std::memcpy(data + L::kHashOffset, h.bytes.data(), 16);
}

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size, unsigned int seed) {
    size = LLVMFuzzerMutate(data, size, max_size);
    // One input in 16 keeps its header as mutated: the hash and size checks get fuzzed too.
    if (seed % 16 != 0) fix_header(data, size);
    return size;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::shared_ptr<const motex::MotionTexture> tex;
    try {
        tex = motex::MotionTexture::from_bytes(std::vector<uint8_t>(data, data + size), "fuzz.mtex");
    } catch (const motex::InputError&) {
        return 0;
    }
    // Accepted: every accessor must be safe, and playback must not misbehave.
    for (uint32_t f = 0; f < tex->frame_count(); ++f) {
        (void)tex->encoded_frame(f);
        (void)tex->transitions_from(f);
    }
    // An accepted surface (UV0, MATL, MIMG) must export: open's checks are the GLB writer's.
    if ((!tex->uv0().empty() || !tex->material().is_null()) && !tex->triangles().empty() &&
        tex->frame_count() <= motex::kMaxGlbSourceFrames) {
        const motex::FrameTerms one = motex::FrameTerms::source(0);
        (void)motex::weights_glb(*tex, std::span<const motex::FrameTerms>(&one, 1));
    }
    try {
        auto cache = std::make_shared<motex::MorphCache>(size_t(64) << 20);
        motex::Player player(tex, cache, 1);
        for (int i = 0; i < 64; ++i) (void)player.next();
    } catch (const std::exception&) {
        // A clear error is fine; a crash, a leak or UB is not.
    }
    return 0;
}
