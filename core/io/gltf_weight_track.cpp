#include "core/io/gltf_weight_track.h"

#include <algorithm>
#include <cmath>

namespace motex {

std::vector<double> WeightTrack::at(double t) const {
    std::vector<double> w(targets);
    // Sample times computed as k / fps may land a rounding error before a key: snap them to it.
    const double tolerance = 1e-6 * std::max(1.0, std::abs(t));
    const size_t upper = size_t(std::upper_bound(times.begin(), times.end(), t + tolerance) - times.begin());
    if (upper == 0 || upper == times.size()) {
        const size_t key = upper == 0 ? 0 : times.size() - 1;
        for (size_t j = 0; j < targets; ++j) w[j] = value(key, j);
        return w;
    }
    const size_t k = upper - 1;
    const double dt = double(times[k + 1]) - times[k];
    const double s = std::clamp((t - times[k]) / dt, 0.0, 1.0);
    for (size_t j = 0; j < targets; ++j) {
        const double a = value(k, j), b = value(k + 1, j);
        switch (kind) {
            case Kind::Step: w[j] = a; break;
            case Kind::Linear: w[j] = a + (b - a) * s; break;
            case Kind::Cubic: {   // glTF Hermite: out-tangent of key k, in-tangent of key k + 1
                const double out_tangent = values[(k * 3 + 2) * targets + j];
                const double in_tangent = values[((k + 1) * 3) * targets + j];
                const double s2 = s * s, s3 = s2 * s;
                w[j] = (2 * s3 - 3 * s2 + 1) * a + (s3 - 2 * s2 + s) * dt * out_tangent + (-2 * s3 + 3 * s2) * b +
                    (s3 - s2) * dt * in_tangent;
                break;
            }
        }
    }
    return w;
}

}   // namespace motex
