// transition_problem (declared in motion_texture.h): the rules a TRNS record, or a transition a
// cursor names, must meet before anything plays it. Apart from the reader, so each transition
// kind's rule sits in one short place (a new kind adds a case here and in morph.cpp's feasible()).
#include <string>

#include "core/format/frame_view.h"
#include "core/format/transition.h"
#include "core/runtime/morph.h"
#include "core/runtime/motion_texture.h"

namespace motex {

std::string transition_problem(const Transition& t, uint32_t frame_count, uint16_t max_steps) {
    if (t.from >= frame_count || t.landing >= frame_count) return "frame out of range";
    if (t.steps == 0) return "steps is 0";
    if (t.steps > max_steps)
        return "longer than the " + std::to_string(max_steps) + " steps the texture's playback.max_steps allows";
    switch (t.kind) {
        case TransitionKind::Cut:
            if (t.steps != 1) return "a cut has exactly 1 step";
            break;
        case TransitionKind::Spline:
            if (t.steps < 2) return "a spline needs at least 2 steps";
            // Its end tangents read the neighbours of from and landing.
            if (frame_count < 2) return "a spline needs a texture of at least 2 frames";
            break;
        case TransitionKind::Blend:
            if (t.steps < 2) return "a blend needs at least 2 steps";
            if (uint64_t(t.from) + t.steps - 1 >= frame_count) return "the blend runs past the last frame";
            if (uint64_t(t.landing) + 1 < t.steps)
                return "the blend's landing is fewer than steps - 1 frames from the start";
            break;
        case TransitionKind::Braked:
            if (t.steps < 3) return "a braked transition needs at least 3 steps";
            if (frame_count < 2) return "a braked transition needs a texture of at least 2 frames";
            break;
        case TransitionKind::Retrace:
            if (t.landing >= t.from) return "a retrace needs a landing before its from frame";
            if (t.turn_steps() == 0) return "a retrace's steps - (from - landing) must be even and at least 2";
            if (frame_count < 2) return "a retrace needs a texture of at least 2 frames";
            break;
        default: return "unknown kind";
    }
    FrameView src{nullptr, frame_count, 1};
    if (!feasible(src, t)) return "not feasible";   // the same rule synthesize() relies on
    return "";
}

}   // namespace motex
