// Procedural demo animations: used by the tests, the quick start and the daemon's built-in
// library, so the project never needs third-party data to run.
#pragma once
#include <string>

#include "core/offline/mesh_sequence.h"

namespace motex {

// "flag": a cloth grid waving in wind (travelling waves, non-periodic over the clip).
// "tree": a trunk with branches swaying (one-shot, not a loop).
// Hard one-shots whose end is far from their start: "collapse" (bends over and stays, nearly
// still at the end), "performer" (175 frames x ~9k vertices: a dance, a near-still pause, a slow
// drift and turn), "drape" (a cloth falling onto a ball and settling).
// frames <= 0: the demo's default length. Deterministic: same name + frames = same bytes.
MeshSequence make_demo(const std::string& name, int frames = 0);
const char* const* demo_names();   // null-terminated list

}   // namespace motex
