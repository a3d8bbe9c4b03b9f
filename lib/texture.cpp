// api::Texture: a facade over core/runtime/motion_texture.h (+ core/tools/analysis.h).
#include <cstring>
#include <string>

#include "core/format/frame_view.h"
#include "core/runtime/cursor.h"
#include "core/runtime/motion_stats.h"
#include "core/tools/analysis.h"
#include "lib/guard.h"
#include "lib/texture_impl.h"

namespace motex::api {

Texture::Texture(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

Texture Texture::open(const std::string& path) {
    return guarded([&] {
        auto impl = std::make_shared<Impl>();
        impl->texture = MotionTexture::open(path);
        impl->cache = std::make_shared<MorphCache>();
        return Texture(std::move(impl));
    });
}

TextureInfo Texture::info() const {
    return guarded([&] {
        const MotionTexture& t = *impl_->texture;
        TextureInfo i;
        i.frames = t.frame_count();
        i.vertices = t.vertex_count();
        i.triangles = uint32_t(t.triangles().size() / 3);
        i.transitions = uint32_t(t.transitions().size());
        i.fps = t.fps();
        // What the builder decided (META stats.loop); textures from before it, measured now.
        const auto stats = t.metadata().value("stats", nlohmann::json::object());
        i.loop = stats.contains("loop") && stats["loop"].is_boolean()
            ? stats["loop"].get<bool>()
            : plays_as_loop(FrameView{t.positions().data(), t.frame_count(), t.vertex_count()});
        i.version = t.version();
        i.name = t.name();
        return i;
    });
}

std::vector<uint32_t> Texture::triangles() const {
    return guarded([&] {
        const auto tris = impl_->texture->triangles();
        return std::vector<uint32_t>(tris.begin(), tris.end());
    });
}

void Texture::source_frame(uint32_t frame, float* xyz, size_t floats) const {
    const MotionTexture& t = *impl_->texture;
    const size_t per = size_t(t.vertex_count()) * 3;
    if (frame >= t.frame_count())
        throw Error(ErrorCode::BadArgument,
                    "source frame " + std::to_string(frame) + " out of range (texture has " +
                        std::to_string(t.frame_count()) + " frames)");
    if (xyz == nullptr || floats < per)
        throw Error(ErrorCode::BadArgument,
                    "buffer of " + std::to_string(floats) + " floats, a frame needs " + std::to_string(per));
    std::memcpy(xyz, t.frame(frame), per * sizeof(float));
}

Analysis Texture::analyze(uint64_t seed, uint64_t frames) const {
    return guarded([&] {
        if (frames < 3) throw Error(ErrorCode::BadArgument, "analyze needs at least 3 frames");
        const QualityReport r = analyze_playback(impl_->texture, seed, frames);
        Analysis a;
        a.seed = r.seed;
        a.frames = r.frames;
        a.accel_ratio = r.accel_ratio;
        a.output_reversals = r.output_flips;
        a.source_reversals = r.source_flips;
        a.coverage = r.coverage;
        a.speed_ratio = r.speed_ratio;
        a.synthesized_share = r.synthesized_share;
        a.ks_accel = r.ks_accel;
        a.ks_speed = r.ks_speed;
        a.worst_stretch = r.worst_stretch;
        a.period = r.period;
        a.transitions = r.transitions;
        a.finite = r.finite;
        return a;
    });
}

void set_cursor_key(const std::string& key) {
    guarded([&] { motex::set_cursor_key(key); });
}

}   // namespace motex::api
