// A glTF animation sampler of morph weights (split out of gltf_morph.cpp): its keys and their
// LINEAR / STEP / CUBICSPLINE interpolation, evaluated at a sample time.
#pragma once
#include <cstddef>
#include <vector>

namespace motex {

// A keyframed sampler of morph weights.
struct WeightTrack {
    std::vector<float> times;
    std::vector<float> values;   // keys x targets, or keys x 3 x targets for CUBICSPLINE
    enum class Kind { Linear, Step, Cubic } kind = Kind::Linear;
    size_t targets = 0;

    float value(size_t key, size_t target) const {
        return kind == Kind::Cubic ? values[(key * 3 + 1) * targets + target] : values[key * targets + target];
    }

    // Weights at time t; clamped to the first and last keys outside them.
    std::vector<double> at(double t) const;
};

}   // namespace motex
