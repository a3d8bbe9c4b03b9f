// Value ranges every stage agrees on: loaders refuse what is outside them, and the .mtex
// reader rejects a file whose data is outside them, so a hand-made file cannot reach the
// arithmetic the builder never produces.
#pragma once

namespace motex {

// Largest |coordinate| accepted: keeps squared distances (the cost matrix) finite in float.
inline constexpr double kMaxCoordinate = 1e15;

}   // namespace motex
