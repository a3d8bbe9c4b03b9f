#include "core/format/node_transform.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/format/value_limits.h"

namespace motex {

namespace {

double at(std::span<const double> m, int row, int col) { return m[size_t(4 * col + row)]; }

double det3(std::span<const double> m) {
    return at(m, 0, 0) * (at(m, 1, 1) * at(m, 2, 2) - at(m, 2, 1) * at(m, 1, 2)) -
        at(m, 0, 1) * (at(m, 1, 0) * at(m, 2, 2) - at(m, 2, 0) * at(m, 1, 2)) +
        at(m, 0, 2) * (at(m, 1, 0) * at(m, 2, 1) - at(m, 2, 0) * at(m, 1, 1));
}

}   // namespace

std::string node_matrix_problem(std::span<const double> m) {
    if (m.size() != 16) return "has " + std::to_string(m.size()) + " numbers, not 16";
    for (size_t i = 0; i < 16; ++i)
        if (!std::isfinite(m[i]) || std::fabs(m[i]) > kMaxCoordinate)
            return "entry " + std::to_string(i) + " is not a finite number within +-1e15";
    if (at(m, 3, 0) != 0 || at(m, 3, 1) != 0 || at(m, 3, 2) != 0 || at(m, 3, 3) != 1)
        return "is not affine (its last row is not 0 0 0 1)";
    double lengths = 1;
    for (int c = 0; c < 3; ++c) lengths *= std::hypot(at(m, 0, c), at(m, 1, c), at(m, 2, c));
    const double d = det3(m);
    if (!(lengths > 0) || !(std::fabs(d) >= 1e-9 * lengths) || !std::isfinite(d))
        return "is singular or nearly so (its columns are nearly coplanar)";
    return "";
}

NodeMatrix node_matrix(std::span<const double> m) {
    if (m.size() != 16) throw std::invalid_argument("node_matrix: needs 16 numbers");
    NodeMatrix out;
    std::copy(m.begin(), m.end(), out.begin());
    return out;
}

NodeMatrix inverse_affine(const NodeMatrix& m) {
    // [A t; 0 1]^-1 = [A^-1  -A^-1 t; 0 1], A^-1 by cofactors.
    const double d = det3(m);
    const auto a = [&](int r, int c) { return at(m, r, c); };
    double inv[3][3];
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            // Cofactor of (c, r), the transposed position: the adjugate.
            const int r0 = (c + 1) % 3, r1 = (c + 2) % 3, c0 = (r + 1) % 3, c1 = (r + 2) % 3;
            inv[r][c] = (a(r0, c0) * a(r1, c1) - a(r0, c1) * a(r1, c0)) / d;
        }
    NodeMatrix out = kIdentityMatrix;
    for (int r = 0; r < 3; ++r) {
        double t = 0;
        for (int c = 0; c < 3; ++c) {
            out[size_t(4 * c + r)] = inv[r][c];
            t -= inv[r][c] * m[size_t(12 + c)];
        }
        out[size_t(12 + r)] = t;
    }
    return out;
}

void transform_points(const NodeMatrix& m, std::span<float> xyz) {
    for (size_t i = 0; i + 2 < xyz.size(); i += 3) {
        const double x = xyz[i], y = xyz[i + 1], z = xyz[i + 2];
        for (size_t r = 0; r < 3; ++r) xyz[i + r] = float(m[r] * x + m[4 + r] * y + m[8 + r] * z + m[12 + r]);
    }
}

}   // namespace motex
