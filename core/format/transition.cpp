#include "core/format/transition.h"

namespace motex {

const char* to_string(TransitionKind k) {
    switch (k) {
        case TransitionKind::Cut: return "cut";
        case TransitionKind::Spline: return "spline";
        case TransitionKind::Blend: return "blend";
        case TransitionKind::Braked: return "braked";
        case TransitionKind::Retrace: return "retrace";
    }
    return "unknown";
}

}   // namespace motex
