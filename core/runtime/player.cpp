#include "core/runtime/player.h"

#include <algorithm>
#include <cmath>

#include "core/format/error.h"
#include "core/runtime/morph.h"
#include "core/runtime/playback_params.h"

namespace motex {

namespace {

constexpr uint16_t kRunCap = 1000;

// splitmix64 finalizer: a stateless random number per (seed, stream index), so a cursor needs
// no generator state and resuming anywhere is exact.
uint64_t mix(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}
double uniform(uint64_t seed, uint64_t index, uint64_t salt) {
    return double(mix(seed ^ mix(index * 2 + salt)) >> 11) * 0x1.0p-53;
}

uint32_t start_frame(const MotionTexture& tex, uint64_t seed) {
    const uint32_t n = tex.frame_count();
    uint32_t playable = 0;
    for (uint32_t f = 0; f < n; ++f) playable += tex.playable(f);
    if (playable == 0) throw InputError(tex.name(), "", "texture has no playable frames");
    uint64_t k = mix(seed ^ 0x5354415254ull) % playable;   // "START"
    for (uint32_t f = 0; f < n; ++f)
        if (tex.playable(f) && k-- == 0) return f;
    return 0;
}

}   // namespace

namespace {
// Planning measures every length up to max_steps in both kinds: about steps^2 x vertices
// vertex-frames synthesized and measured, under the session's lock. A texture's limits are
// untrusted like the rest of the file, so lengths are capped to keep steps^2 x vertices within
// what a default 64-step plan on horse-gallop's 8,431 vertices costs (3.5e7): a texture of
// 200,000 vertices plans at most 14 steps on demand.
constexpr double kPlanBudget = 4e7;

uint16_t on_demand_max_steps(const MotionTexture& texture, const PlaybackParams& p) {
    const double cap = std::sqrt(kPlanBudget / std::max<uint32_t>(texture.vertex_count(), 1));
    return uint16_t(std::clamp<double>(std::min<double>(p.limits.max_steps, cap), 1, kMaxTransitionSteps));
}

Transition plan_on_demand(const MotionTexture& texture, const PlaybackParams& p, uint32_t from, uint32_t target) {
    FrameView src{texture.positions().data(), texture.frame_count(), texture.vertex_count()};
    MorphLimits limits = p.limits;
    limits.max_steps = on_demand_max_steps(texture, p);
    Transition t = plan_to(src, from, target, p.mode, limits).transition;
    if (t.landing != target) {
        // Every length was too fast for the source's tempo (a far target on a slow clip), so
        // nothing was measured and the plan is no transition at all: planned as it was, that
        // replayed `from` and dropped the request. The least bad length by the other measures.
        limits.speed_band = 0;
        t = plan_to(src, from, target, p.mode, limits).transition;
    }
    return t;
}
}   // namespace

Transition plan_on_demand(const MotionTexture& texture, uint32_t from, uint32_t target) {
    return plan_on_demand(texture, playback_params(texture), from, target);
}

Player::Player(std::shared_ptr<const MotionTexture> texture, std::shared_ptr<MorphCache> cache, uint64_t seed)
    : texture_(std::move(texture)), cache_(std::move(cache)), params_(playback_params(*texture_)) {
    state_.texture = texture_->version_id();
    state_.seed = seed;
    state_.frame = start_frame(*texture_, seed);
}

Player::Player(std::shared_ptr<const MotionTexture> texture, std::shared_ptr<MorphCache> cache, const Cursor& c)
    : texture_(std::move(texture)), cache_(std::move(cache)), params_(playback_params(*texture_)), state_(c) {
    const MotionTexture& tex = *texture_;
    const uint32_t n = tex.frame_count();
    if (c.texture != tex.version_id()) throw CursorError("cursor is for another texture version");
    if (c.frame >= n) throw CursorError("cursor frame out of range");
    if (c.pending != kNoFrame && (c.pending >= n || !tex.playable(c.pending)))
        throw CursorError("cursor names an invalid transition target");
    if (c.flags & ~(kCursorCutLanding | kCursorLanding | kCursorOnDemand))
        throw CursorError("cursor has unknown flags");
    const bool in_transition = c.step > 0 || (c.flags & (kCursorCutLanding | kCursorLanding));
    if (!in_transition) {
        if (!tex.playable(c.frame)) throw CursorError("cursor frame is not playable");
        return;
    }
    const Transition& t = c.transition;
    // Its frames are synthesized on resume: only what this texture could have planned itself
    // (graph transitions exist in TRNS, below; on-demand ones within the planning cap).
    // Graph transitions: the bound open() checks TRNS with (a one-shot's way back may be longer
    // than max_steps); the record itself is looked up below.
    const uint16_t max_steps =
        (c.flags & kCursorOnDemand) ? on_demand_max_steps(tex, params_) : max_record_steps(params_.limits.max_steps, n);
    if (const std::string why = transition_problem(t, n, max_steps); !why.empty())
        throw CursorError("cursor names an invalid transition: " + why);
    if (c.step >= t.steps) throw CursorError("cursor step out of range");
    if (c.step == 0 && c.frame != t.landing) throw CursorError("cursor landing does not match its transition");
    if (c.flags & kCursorOnDemand) {
        if (!tex.playable(t.landing)) throw CursorError("cursor names an invalid transition target");
    } else {
        auto choices = tex.transitions_from(t.from);
        if (std::none_of(choices.begin(), choices.end(), [&](const Transition& x) { return x.same_path(t); }))
            throw CursorError("cursor names a transition this texture does not have");
        // Keep the stored cost and weight.
        for (const Transition& x : choices)
            if (x.same_path(t)) state_.transition = x;
    }
}

void Player::request_transition(uint32_t target) {
    if (target >= texture_->frame_count()) throw UsageError("frame " + std::to_string(target) + " is out of range");
    if (!texture_->playable(target)) throw UsageError("frame " + std::to_string(target) + " is not playable");
    state_.pending = target;
}

const PlayedFrame& Player::next() {
    const MotionTexture& tex = *texture_;
    out_ = PlayedFrame{};
    out_.index = state_.index;
    out_.on_demand = (state_.flags & kCursorOnDemand) != 0;
    if (state_.step > 0) {
        // A synthesized frame of the active transition.
        const Transition& t = state_.transition;
        // The same terms synthesize() summed into the positions (O(1): a few multiplies).
        out_.terms = terms_of(tex.frame_count(), t, state_.step);
        if (frame_data_) {
            const MorphFrames& m = morph(t, delta_frames_);
            if (owner_ != morph_) owner_ = morph_;   // (a refcount change once per transition)
            const size_t per = size_t(tex.vertex_count()) * 3;
            out_.positions = m.positions.data() + (state_.step - 1) * per;
            out_.encoded = m.encoded[state_.step - 1];
            if (delta_frames_) {
                out_.grid_key = m.grid()->keys[state_.step - 1];
                if (!first_) out_.grid_delta = m.grid()->deltas[state_.step - 1];
            }
        }
        first_ = false;
        out_.transition = t;
        out_.step = state_.step;
        out_.transition_start = state_.step == 1;
        ++state_.index;
        if (state_.step + 1u < t.steps) {
            ++state_.step;
        } else {
            state_.step = 0;
            state_.frame = t.landing;
            state_.flags = uint8_t(kCursorLanding | (state_.flags & kCursorOnDemand));
        }
        return out_;
    }
    const uint32_t f = state_.frame;
    if (owner_) owner_.reset();   // the texture's bytes, unless a delta below says otherwise
    out_.source_frame = f;
    out_.positions = tex.frame(f);
    out_.terms = FrameTerms::source(f);   // cut landings, way-back landings and normal steps alike
    out_.encoded = tex.encoded_frame(f);
    const bool landing = (state_.flags & (kCursorCutLanding | kCursorLanding)) != 0;
    if (landing) {
        out_.transition = state_.transition;
        out_.step = state_.transition.steps;
        out_.transition_start = (state_.flags & kCursorCutLanding) != 0;
    } else {
        out_.on_demand = false;
    }
    if (delta_frames_) {
        out_.grid_key = tex.encoded_key(f);
        if (!first_ && landing) {
            // The last step of the transition (a cut's only one) lives with its morph frames.
            out_.grid_delta = morph(state_.transition, true).grid()->deltas.back();
            if (owner_ != morph_) owner_ = morph_;
        } else if (!first_) {
            out_.grid_delta = tex.encoded_step(f - 1);   // arrived by the normal step f - 1 -> f
        }
    }
    first_ = false;
    ++state_.index;
    decide_after(f);
    return out_;
}

// (A player switched to delta frames mid-transition needs them for this one too.)
const MorphFrames& Player::morph(const Transition& t, bool grid) {
    if (!morph_ || !morph_->transition.same_path(t) || (grid && !morph_->grid()))
        morph_ = cache_->get(*texture_, t, grid);
    return *morph_;
}

// Chooses what follows source frame `f` (just emitted at index - 1): the next frame, or a
// transition. Leaving needs at least one normal step into `f`, so that the frames around every
// transition are the ones its plan was measured with.
void Player::decide_after(uint32_t f) {
    const MotionTexture& tex = *texture_;
    const uint32_t n = tex.frame_count();
    const bool arrived_normally = state_.run >= 1 && !(state_.flags & (kCursorCutLanding | kCursorLanding));
    state_.flags = 0;
    auto start = [&](const Transition& t, uint8_t extra) {
        state_.transition = t;
        state_.run = 0;
        if (t.steps == 1) {
            state_.step = 0;
            state_.frame = t.landing;
            state_.flags = uint8_t(kCursorCutLanding | extra);
        } else {
            state_.step = 1;
            state_.flags = extra;
        }
        morph_.reset();
    };
    if (state_.pending != kNoFrame) {
        Transition t = plan_on_demand(tex, params_, f, state_.pending);
        state_.pending = kNoFrame;
        start(t, kCursorOnDemand);
        return;
    }
    const bool dead_end = f + 1 >= n || !tex.playable(f + 1);
    auto choices = tex.transitions_from(f);
    const uint64_t at = state_.index - 1;
    if (!choices.empty() &&
        (dead_end || (arrived_normally && uniform(state_.seed, at, 0) < params_.leave_probability))) {
        double total = 0;
        for (const Transition& t : choices) total += t.weight;
        double r = uniform(state_.seed, at, 1) * total;
        const Transition* pick = &choices.back();
        for (const Transition& t : choices) {
            if (r < t.weight) {
                pick = &t;
                break;
            }
            r -= t.weight;
        }
        start(*pick, 0);
        return;
    }
    if (dead_end) {
        // Only reachable through an on-demand landing on a frame with no way forward:
        // morph to the start frame of this seed so playback never stops.
        start(plan_on_demand(tex, params_, f, start_frame(tex, state_.seed ^ at)), kCursorOnDemand);
        return;
    }
    state_.frame = f + 1;
    state_.run = uint16_t(std::min<int>(state_.run + 1, kRunCap));
}

}   // namespace motex
