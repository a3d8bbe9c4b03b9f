// An opened .mtex: read-only, shareable. Copies are cheap handles to the same mapped file;
// every Player made from it shares one cache of synthesized frames. Thread-safe to share.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "motex/error.h"
#include "motex/export.h"

namespace motex::api {

struct TextureInfo {
    uint32_t frames = 0;        // source frames
    uint32_t vertices = 0;      // per frame; a frame is vertices x 3 floats (xyz)
    uint32_t triangles = 0;     // faces of the topology
    uint32_t transitions = 0;   // in the transition graph
    float fps = 0;
    bool loop = false;     // the source plays as a loop (else a one-shot: playback morphs back from its end)
    std::string version;   // content hash, 32 lowercase hex characters (changes with any content)
    std::string name;      // the source's name
};

// Playback quality figures relative to the source (`motex analyze`, core/tools/analysis.h).
struct Analysis {
    uint64_t seed = 0, frames = 0;
    double accel_ratio = 0;              // max vertex acceleration, output / source
    double output_reversals = 0;         // largest share of vertices reversing in one step (output)
    double source_reversals = 0;         // the same in the source
    double coverage = 0;                 // share of source frames the output shows
    double speed_ratio = 0;              // mean vertex speed, output / source
    double synthesized_share = 0;        // share of output frames that are morph frames
    double ks_accel = 0, ks_speed = 0;   // Kolmogorov-Smirnov distances to the source
    double worst_stretch = 0;            // over-visiting of one quarter of the clip (> 2: an attractor)
    uint64_t period = 0;                 // 0: the output does not repeat
    uint64_t transitions = 0;            // transitions taken
    bool finite = true;                  // no NaN or infinity in any output frame
};

class MOTEX_API Texture {
public:
    // Maps and fully validates the file. Throws Error (BadFile) naming the file and offset.
    static Texture open(const std::string& path);

    TextureInfo info() const;
    // Vertex indices of the faces, 3 per triangle.
    std::vector<uint32_t> triangles() const;
    // Copies source frame `frame` (vertices x 3 floats) to `xyz`, which holds `floats` floats.
    // Throws Error (BadArgument) for a frame out of range or a buffer too small.
    void source_frame(uint32_t frame, float* xyz, size_t floats) const;
    // Plays `frames` frames from `seed` and measures them (seconds for long clips).
    Analysis analyze(uint64_t seed, uint64_t frames) const;

    struct Impl;   // the engine's texture and morph cache (lib/texture_impl.h)
    const Impl& impl() const { return *impl_; }

private:
    explicit Texture(std::shared_ptr<const Impl> impl);
    std::shared_ptr<const Impl> impl_;
};

// The key that authenticates cursors (HMAC), at least 16 bytes. Until set, the built-in key of
// the `motex` CLI, so cursors move between the CLI and this library; motexd's cursors need its
// --cursor-key-file content. Set it before any thread makes or reads cursors.
MOTEX_API void set_cursor_key(const std::string& key);

}   // namespace motex::api
