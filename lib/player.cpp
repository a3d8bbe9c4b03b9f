// api::Player: a facade over core/runtime/player.h. The engine's player returns pointers valid
// until its next call; the facade copies the positions into the caller's buffer instead.
#include <cstring>
#include <string>

#include "core/runtime/cursor.h"
#include "core/runtime/player.h"
#include "lib/guard.h"
#include "lib/texture_impl.h"
#include "motex/player.h"

namespace motex::api {

struct Player::Impl {
    Texture texture;
    motex::Player player;
};

Player::Player(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Player::Player(Player&&) noexcept = default;
Player& Player::operator=(Player&&) noexcept = default;
Player::~Player() = default;

Player Player::from_seed(const Texture& texture, uint64_t seed) {
    return guarded([&] {
        const Texture::Impl& t = texture.impl();
        return Player(std::make_unique<Impl>(Impl{texture, motex::Player(t.texture, t.cache, seed)}));
    });
}

Player Player::from_cursor(const Texture& texture, const std::string& cursor) {
    return guarded([&] {
        const Texture::Impl& t = texture.impl();
        return Player(std::make_unique<Impl>(Impl{texture, motex::Player(t.texture, t.cache, decode_cursor(cursor))}));
    });
}

Frame Player::next(float* xyz, size_t floats) {
    const size_t per = size_t(impl_->player.texture().vertex_count()) * 3;
    if (xyz == nullptr || floats < per)   // checked first: a refused call does not advance
        throw Error(ErrorCode::BadArgument,
                    "buffer of " + std::to_string(floats) + " floats, a frame needs " + std::to_string(per));
    return guarded([&] {
        const PlayedFrame& p = impl_->player.next();
        std::memcpy(xyz, p.positions, per * sizeof(float));
        Frame f;
        f.index = p.index;
        f.source_frame = p.source_frame == kNoFrame ? kSynthesized : p.source_frame;
        f.transition_start = p.transition_start;
        f.on_demand = p.on_demand;
        f.term_count = p.terms.count;
        for (int i = 0; i < p.terms.count; ++i)
            f.terms[i] = {p.terms.term[size_t(i)].frame, p.terms.term[size_t(i)].weight};
        return f;
    });
}

std::string Player::cursor() const {
    return guarded([&] { return encode_cursor(impl_->player.cursor()); });
}

void Player::request_transition(uint32_t target) {
    guarded([&] { impl_->player.request_transition(target); });
}

const Texture& Player::texture() const { return impl_->texture; }

}   // namespace motex::api
