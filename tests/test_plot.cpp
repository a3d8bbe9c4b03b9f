// Cost-matrix heatmap PNG: format, size, colour scale and transition marks.
#include <catch2/catch.hpp>

#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_STATIC
#include <stb/stb_image.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "core/format/error.h"
#include "core/tools/plot.h"

using namespace motex;

namespace {

struct Image {
    int w = 0, h = 0;
    std::vector<uint8_t> rgb;
    const uint8_t* at(int x, int y) const { return &rgb[(size_t(y) * w + x) * 3]; }
    bool is_mark(int x, int y) const { return std::memcmp(at(x, y), kPlotMark, 3) == 0; }
    int brightness(int x, int y) const { return at(x, y)[0] + at(x, y)[1] + at(x, y)[2]; }
};

Image decode(const std::vector<uint8_t>& png) {
    Image img;
    int comp = 0;
    uint8_t* data = stbi_load_from_memory(png.data(), int(png.size()), &img.w, &img.h, &comp, 3);
    REQUIRE(data != nullptr);
    img.rgb.assign(data, data + size_t(img.w) * img.h * 3);
    stbi_image_free(data);
    return img;
}

uint32_t be32(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

std::vector<float> ramp(uint32_t n) {   // cost(i, j) = |i - j|, growing away from the diagonal
    std::vector<float> c(size_t(n) * n);
    for (uint32_t i = 0; i < n; ++i)
        for (uint32_t j = 0; j < n; ++j) c[size_t(i) * n + j] = float(i > j ? i - j : j - i);
    return c;
}

}   // namespace

TEST_CASE("plot is a PNG of the documented size", "[plot]") {
    const uint32_t n = 10;
    const std::vector<float> cost = ramp(n);
    const std::vector<uint8_t> png = plot_cost_matrix_png(cost, n, {});
    REQUIRE(png.size() > 33);
    const uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    CHECK(std::memcmp(png.data(), signature, 8) == 0);
    CHECK(std::memcmp(png.data() + 12, "IHDR", 4) == 0);
    const uint32_t w = be32(png.data() + 16), h = be32(png.data() + 20);
    CHECK(w == 510);   // 51 px per frame
    CHECK(h == 510);
    CHECK(plot_layout(n).size == 510);
    const Image img = decode(png);
    CHECK(img.w == 510);
    CHECK(img.h == 510);

    CHECK(plot_layout(n, PlotOptions{3}).size == 30);
    CHECK(decode(plot_cost_matrix_png(cost, n, {}, PlotOptions{3})).w == 30);
    CHECK(plot_layout(512).size == 512);
    CHECK(plot_layout(600).size == 300);    // 2 frames per pixel
    CHECK(plot_layout(2000).size == 500);   // 4 frames per pixel
    CHECK(plot_layout(1).size == 512);
}

TEST_CASE("plot colours are log-scaled, cheap is dark", "[plot]") {
    const uint32_t n = 64;
    const Image img = decode(plot_cost_matrix_png(ramp(n), n, {}));
    const PlotLayout l = plot_layout(n);
    const int y = int(l.center(0));
    const int near = img.brightness(int(l.center(1)), y), mid = img.brightness(int(l.center(8)), y),
              far = img.brightness(int(l.center(63)), y), diag = img.brightness(int(l.center(0)), y);
    CHECK(diag <= near);
    CHECK(near < mid);
    CHECK(mid < far);
    // Yellow at the expensive end, dark blue/purple at the cheap end.
    const uint8_t* hot = img.at(int(l.center(63)), y);
    CHECK(hot[0] > 200);
    CHECK(hot[1] > 200);
    CHECK(hot[2] < 100);
    const uint8_t* cold = img.at(int(l.center(0)), y);
    CHECK(cold[2] > cold[1]);
    // Outliers do not flatten the scale: a huge value and a NaN leave the rest as it was.
    std::vector<float> c = ramp(n);
    c[5] = 1e30f;
    c[6] = std::nanf("");
    const Image img2 = decode(plot_cost_matrix_png(c, n, {}));
    CHECK(img2.brightness(int(l.center(8)), y) == mid);
}

TEST_CASE("plot marks transitions where the matrix chose them: (from, landing - steps)", "[plot]") {
    const uint32_t n = 10;
    Transition t;
    t.from = 2;
    t.landing = 9;
    t.steps = 2;   // matched with frame 7
    const Transition ts[] = {t};
    const Image img = decode(plot_cost_matrix_png(ramp(n), n, ts));
    const PlotLayout l = plot_layout(n);
    const int x = int(l.center(7)), y = int(l.center(2));
    CHECK(img.is_mark(x, y));
    CHECK(img.is_mark(x + 2, y));   // the cross's arms
    CHECK(img.is_mark(x, y - 2));
    CHECK_FALSE(img.is_mark(int(l.center(2)), int(l.center(7))));   // not the transpose
    CHECK_FALSE(img.is_mark(int(l.center(0)), int(l.center(0))));

    // Without upscaling (one pixel per frame) the mark is still a visible cross.
    const Image one = decode(plot_cost_matrix_png(ramp(n), n, ts, PlotOptions{1}));
    CHECK(one.w == 10);
    CHECK(one.is_mark(7, 2));
    CHECK(one.is_mark(9, 2));
    CHECK(one.is_mark(7, 0));
    CHECK_FALSE(one.is_mark(0, 9));

    // Out-of-range transitions are ignored.
    Transition bad;
    bad.from = 3;
    bad.landing = 99;
    const Transition tb[] = {bad};
    CHECK_NOTHROW(plot_cost_matrix_png(ramp(n), n, tb));
}

TEST_CASE("downsampled plot keeps cheap transitions visible", "[plot]") {
    const uint32_t n = 1000;   // 2 frames per pixel, 500 px
    std::vector<float> c(size_t(n) * n, 10.0f);
    for (uint32_t i = 0; i < n; ++i) c[size_t(i) * n + i] = 0.0f;
    for (uint32_t i = 0; i < n; ++i)
        for (uint32_t j = 0; j < n; ++j)
            if (i != j) {
                const uint32_t d = i > j ? i - j : j - i;
                c[size_t(i) * n + j] = d <= 8 ? float(d) : 10.0f + float((i * 7 + j * 13) % 10);
            }
    c[size_t(101) * n + 901] = 0.01f;   // one cheap pair
    Transition t;
    t.from = 300;
    t.landing = 601;   // one step after its match, 600
    const Transition ts[] = {t};
    const std::vector<uint8_t> png = plot_cost_matrix_png(c, n, ts);
    const Image img = decode(png);
    REQUIRE(img.w == 500);
    CHECK(be32(png.data() + 16) == 500);
    CHECK(img.brightness(450, 50) < img.brightness(449, 50));
    CHECK(img.brightness(450, 50) < img.brightness(451, 51));
    CHECK(img.is_mark(300, 150));
    CHECK(img.is_mark(302, 150));
}

TEST_CASE("plot rejects bad input", "[plot]") {
    std::vector<float> c(8);
    CHECK_THROWS_AS(plot_cost_matrix_png(c, 3, {}), UsageError);
    CHECK_THROWS_AS(plot_cost_matrix_png(c, 0, {}), UsageError);
    std::vector<float> big(100 * 100);
    CHECK_THROWS_AS(plot_cost_matrix_png(big, 100, {}, PlotOptions{1000}), UsageError);
    // Constant and all-zero matrices are fine.
    std::vector<float> z(16, 0.0f);
    CHECK(decode(plot_cost_matrix_png(z, 4, {})).w == 512);
    std::vector<float> k(16, 3.0f);
    CHECK(decode(plot_cost_matrix_png(k, 4, {})).w == 512);
}
