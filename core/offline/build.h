// The offline build: a mesh sequence in, a .mtex image out. Cost matrix, transition choice,
// morph planning, strongly connected playable set, Draco pre-encoding of every source frame.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/offline/cost_matrix.h"
#include "core/format/draco_codec.h"
#include "core/offline/mesh_sequence.h"
#include "core/runtime/morph.h"
#include "core/offline/mtex_file.h"
#include "core/offline/progress.h"
#include "core/format/transition.h"

namespace motex {

struct TransitionParams {
    TransitionMode mode = TransitionMode::Auto;   // Auto: per transition, the kind that measures best
    float spacing = 0.0f;                         // min frames between transition locations; 0: about frames / 12
    int max_choices = 3;                          // transitions offered at one location
    int max_locations = 0;                        // 0: no limit beyond spacing
    float min_jump = 0.0f;                        // min |landing - from| in frames; 0: max(2, frames / 15)
    float accel_budget = 1.0f;                    // synthesized frames keep accel <= this x the source's max
    float flip_margin = 0.01f;                    // ... and reversal share <= the source's max + this
    int max_steps = 64;
    // Chance of taking a transition at a location; 0: chosen at build time by simulating the walk
    // (the largest that keeps synthesized frames a small share of the output).
    float leave_probability = 0.0f;
};

struct BuildParams {
    CostParams cost;
    TransitionParams transitions;
    DracoSettings draco;
    // Delta frames (core/format/grid_codec.h): the grid keeps every vertex within this fraction of the
    // bounding-box diagonal; 0 builds no delta frames.
    double grid_error = 5e-4;
    int threads = 0;
};

nlohmann::json to_json(const BuildParams& p);

// Builds the contents of a .mtex. Throws InputError (bad sequence), Cancelled (progress returned false).
MtexContents build_texture(const MeshSequence& seq, const BuildParams& params, const ProgressFn& progress = {});

}   // namespace motex
