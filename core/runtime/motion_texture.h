// A built motion texture, read-only: what playback and the daemon use. It is a view over
// one contiguous .mtex image (a mmap of the file, or bytes in memory); every accessor is a
// pointer into it, so opening a texture costs one read or mmap plus validation.
#pragma once
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "core/format/grid_codec.h"
#include "core/format/transition.h"

namespace motex {

// Largest META "fps" a texture may declare (pacing divides by it).
inline constexpr double kMaxTextureFps = 10000;

// Why `t` cannot be played on a texture of `frame_count` frames whose playback.max_steps is
// `max_steps` ("" when it can): the frames synthesize() reads must exist. open() checks every
// TRNS record with it, Player every transition a cursor names.
std::string transition_problem(const Transition& t, uint32_t frame_count, uint16_t max_steps);

class MotionTexture {
public:
    // Maps a .mtex file and validates it (magic, version, sizes, content hash, record ranges).
    // Throws InputError naming the file and the offending offset. The whole file is read
    // once to check the hash. (The mapping is MAP_PRIVATE: replace .mtex files by rename,
    // as write_file_atomic does, never by rewriting them in place.)
    static std::shared_ptr<const MotionTexture> open(const std::string& path);
    // Same, over bytes already in memory (`source` names them in errors).
    static std::shared_ptr<const MotionTexture> from_bytes(std::vector<uint8_t> bytes, const std::string& source);

    // Content hash of the whole image, 32 lowercase hex chars: the texture's version.
    const std::string& version() const { return version_; }
    // First 64 bits of the content hash (what cursors carry).
    uint64_t version_id() const { return version_id_; }

    uint32_t frame_count() const { return frame_count_; }
    uint32_t vertex_count() const { return vertex_count_; }
    float fps() const { return fps_; }
    const std::string& name() const { return name_; }

    std::span<const uint32_t> triangles() const { return triangles_; }
    const float* frame(uint32_t f) const { return positions_.data() + size_t(f) * vertex_count_ * 3; }
    std::span<const float> positions() const { return positions_; }   // all frames, frame-major xyz

    // Draco buffers: each source frame's positions (a point cloud in topology vertex order),
    // and the topology mesh (faces + frame 0 positions) whose index buffer clients keep.
    std::span<const uint8_t> encoded_frame(uint32_t f) const;   // throws std::out_of_range
    std::span<const uint8_t> encoded_topology() const { return encoded_topology_; }

    // Delta frames (core/format/grid_codec.h), when the texture was built with a grid: the key frame of
    // source frame f, and the step f -> f + 1 (empty for the last frame). Both throw
    // std::out_of_range for a bad f, std::logic_error without a grid.
    bool has_grid() const { return grid_.valid(); }
    const Grid& grid() const { return grid_; }
    std::span<const uint8_t> encoded_key(uint32_t f) const;
    std::span<const uint8_t> encoded_step(uint32_t f) const;

    // A glTF source's surface (core/format/surface.h; sections UV0, MATL, MIMG), validated at open:
    // TEXCOORD_0 per vertex (empty: none), the material document (null: none) and its images.
    std::span<const float> uv0() const { return uv0_; }
    const nlohmann::json& material() const { return material_; }
    std::span<const std::span<const uint8_t>> material_images() const { return material_images_; }

    // A glTF source's node world matrix (section XFRM, core/format/node_transform.h), already
    // applied to every frame: 16 doubles column-major, or empty (none: local space = world space).
    std::span<const double> node_transform() const { return node_transform_; }

    std::span<const float> cost_matrix() const { return cost_; }               // n x n row-major
    std::span<const Transition> transitions() const { return transitions_; }   // sorted by from
    std::span<const Transition> transitions_from(uint32_t f) const;            // throws std::out_of_range
    bool playable(uint32_t f) const { return playable_[f] != 0; }              // in the strongly connected set

    // Build parameters, statistics, source description, Draco settings (JSON object).
    const nlohmann::json& metadata() const { return metadata_; }

    std::span<const uint8_t> bytes() const { return bytes_; }   // the whole .mtex image
    size_t size_bytes() const { return bytes_.size(); }

    struct Storage;   // owner of the bytes (mmap or vector); defined in motion_texture.cpp
    // Parses and validates the image `storage` holds (what open and from_bytes call).
    MotionTexture(std::shared_ptr<Storage> storage, const std::string& source);

private:
    // The validating reader (motion_texture_read.cpp): fills every field from bytes_, in stages;
    // throws InputError naming `source` and the byte offset of the first fault.
    struct Image;
    void read(const std::string& source);
    void read_meta(const Image& image);
    void read_frames(const Image& image);
    void read_transitions(const Image& image);
    void read_frame_offsets(const Image& image);
    void read_delta_frames(const Image& image);
    void read_surface(const Image& image);

    std::shared_ptr<Storage> storage_;
    std::span<const uint8_t> bytes_;
    std::string version_, name_;
    uint64_t version_id_ = 0;
    uint32_t frame_count_ = 0, vertex_count_ = 0;
    float fps_ = 0;
    std::span<const uint32_t> triangles_;
    std::span<const float> positions_;
    std::span<const uint64_t> frame_offsets_;   // frame_count + 1 offsets into encoded_frames_
    std::span<const uint8_t> encoded_frames_;
    std::span<const uint8_t> encoded_topology_;
    Grid grid_;
    std::span<const uint64_t> key_offsets_, step_offsets_;
    std::span<const uint8_t> keys_, steps_;
    std::span<const float> cost_;
    std::span<const Transition> transitions_;
    std::span<const uint32_t> transition_index_;   // frame_count + 1 offsets into transitions_
    std::span<const uint8_t> playable_;
    nlohmann::json metadata_;
    std::span<const float> uv0_;
    nlohmann::json material_;
    std::vector<std::span<const uint8_t>> material_images_;
    std::span<const double> node_transform_;
};

}   // namespace motex
