// Procedural demo animations: used by the tests, the quick start and the daemon's built-in
// library, so the project never needs third-party data to run.
#pragma once
#include <string>

#include "core/mesh_sequence.h"

namespace motex {

// "flag": a cloth grid waving in wind (travelling waves, non-periodic over the clip).
// "tree": a trunk with branches swaying (one-shot, not a loop).
// frames <= 0: the demo's default length. Deterministic: same name + frames = same bytes.
MeshSequence make_demo(const std::string& name, int frames = 0);
const char* const* demo_names();   // null-terminated list

}  // namespace motex
