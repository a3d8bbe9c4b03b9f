// What a public Texture handle holds: the engine's texture and the morph cache every Player
// made from it shares (so a transition is synthesized once per process, as in motexd).
#pragma once
#include <memory>

#include "core/runtime/morph_cache.h"
#include "core/runtime/motion_texture.h"
#include "motex/texture.h"

namespace motex::api {

struct Texture::Impl {
    std::shared_ptr<const MotionTexture> texture;
    std::shared_ptr<MorphCache> cache;
};

}   // namespace motex::api
