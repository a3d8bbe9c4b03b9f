// FRAME payloads -> positions, for every encoding (STREAM.md "Frame encodings"): give it each
// HELLO and every FRAME of a connection in order. Shared by the `motex` CLI, tests and benches.
// encoding=weights needs the basis (the source frames, GET /v1/textures/{id}/basis, read with
// BasisReader below) before its first HELLO: set_basis().
// Header-only over core's Draco codecs (link motex_core).
#pragma once
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <algorithm>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/format/draco_codec.h"
#include "core/format/grid_codec.h"
#include "proto/hello.h"
#include "proto/stream.h"
#include "proto/weights.h"

namespace motex::proto {

// The source frames of one texture version, as a weights stream's terms weigh them.
struct Basis {
    std::string texture, version;
    std::string precision;   // "stored" (the texture's Draco) or "exact" (lossless float32)
    uint32_t frames = 0, vertices = 0;
    std::vector<float> positions;   // frames x vertices x 3
    const float* frame(uint32_t f) const { return positions.data() + size_t(f) * vertices * 3; }
};

// Reads a basis stream (HELLO with "basis": true, then one FRAME per source frame f with
// source_frame f, then END complete) into a Basis. Throws StreamError naming what is wrong.
class BasisReader {
public:
    // The basis is allocated when its HELLO arrives, so the HELLO's size is bounded by the caller:
    // 2^28 floats (1 GiB, e.g. 2,000 frames of 44,000 vertices) unless it passes its own.
    static constexpr uint64_t kDefaultMaxFloats = uint64_t(1) << 28;
    explicit BasisReader(uint64_t max_floats = kDefaultMaxFloats) : max_floats_(max_floats) {}

    void hello(const Hello& h) {
        if (!h.basis_stream) throw StreamError("motex basis: the HELLO is not a basis stream's (\"basis\": true)");
        if (h.encoding != kEncodingDraco)
            throw StreamError("motex basis: unknown basis encoding \"" + h.encoding + "\"");
        if (h.frames == 0 || h.vertices == 0) throw StreamError("motex basis: HELLO has no frame or vertex count");
        if (uint64_t(h.frames) * h.vertices * 3 > max_floats_)
            throw StreamError("motex basis: " + std::to_string(h.frames) + " frames of " + std::to_string(h.vertices) +
                              " vertices is over this reader's limit of " + std::to_string(max_floats_) + " floats");
        b_ = Basis{};
        b_.texture = h.texture;
        b_.version = h.version;
        b_.precision = h.precision.value_or("stored");
        b_.frames = h.frames;
        b_.vertices = h.vertices;
        b_.positions.assign(size_t(h.frames) * h.vertices * 3, 0.0f);
        seen_.assign(h.frames, false);
        got_ = 0;
        started_ = true;
    }
    void frame(const FrameHeader& h, std::span<const uint8_t> payload) {
        if (!started_) throw StreamError("motex basis: FRAME before HELLO");
        const uint32_t f = h.source_frame;
        if (f >= b_.frames || seen_[f])
            throw StreamError("motex basis: frame " + std::to_string(h.index) + " names source frame " +
                              std::to_string(f) + (f < b_.frames ? " twice" : " out of range"));
        std::vector<float> pos;
        try {
            pos = decode_positions(payload);
        } catch (const std::exception& e) {
            throw StreamError("motex basis: source frame " + std::to_string(f) + ": " + e.what());
        }
        if (pos.size() != size_t(b_.vertices) * 3)
            throw StreamError("motex basis: source frame " + std::to_string(f) + " has " +
                              std::to_string(pos.size() / 3) + " vertices, HELLO said " + std::to_string(b_.vertices));
        std::copy(pos.begin(), pos.end(), b_.positions.begin() + std::ptrdiff_t(size_t(f) * b_.vertices * 3));
        seen_[f] = true;
        ++got_;
    }
    bool complete() const { return started_ && got_ == b_.frames; }
    // The basis; throws unless every source frame arrived.
    Basis take() {
        if (!complete())
            throw StreamError("motex basis: got " + std::to_string(got_) + " of " + std::to_string(b_.frames) +
                              " source frames");
        started_ = false;
        return std::move(b_);
    }

private:
    uint64_t max_floats_;
    Basis b_;
    std::vector<bool> seen_;
    uint32_t got_ = 0;
    bool started_ = false;
};

class FrameDecoder {
public:
    // A new connection's HELLO: its encoding, grid and vertex count. Throws StreamError.
    // A reconnect on the same grid keeps the reconstruction: a resumed stream starts with a key,
    // but when that key repeats a frame the client already has (and drops), the deltas after it
    // continue from the frame the client holds, which is the same frame.
    void hello(const Hello& h) {
        weights_ = false;
        if (h.weights()) {
            if (!h.basis) throw StreamError("motex stream: HELLO has no basis for encoding=weights");
            if (!basis_ || basis_->version != h.basis->version)
                throw StreamError("motex stream: no basis for version " + h.basis->version + ": fetch " + h.basis->url +
                                  " first (FrameDecoder::set_basis)");
            if (basis_->frames != h.basis->frames || (h.vertices && basis_->vertices != h.vertices))
                throw StreamError("motex stream: the basis has " + std::to_string(basis_->frames) + " frames of " +
                                  std::to_string(basis_->vertices) + " vertices, HELLO says " +
                                  std::to_string(h.basis->frames) + " of " + std::to_string(h.vertices));
            weights_ = true;
            rec_.reset();
        } else if (h.encoding == kEncodingDelta) {
            if (!h.grid) throw StreamError("motex stream: HELLO has no valid grid for encoding=delta");
            const Grid& g = *h.grid;
            if (!rec_ || h.vertices != vertices_ || !(grid_ == g)) rec_.emplace(g, h.vertices);
            grid_ = g;
        } else if (h.encoding == kEncodingDraco) {
            rec_.reset();
        } else {
            throw StreamError("motex stream: unknown encoding \"" + h.encoding + "\"");
        }
        vertices_ = h.vertices;
    }
    void hello(const nlohmann::json& h) { hello(Hello::from_json(h)); }

    bool delta() const { return rec_.has_value(); }
    bool weights() const { return weights_; }
    // The source frames a weights stream's HELLO names (its version); kept across HELLOs.
    void set_basis(std::shared_ptr<const Basis> b) { basis_ = std::move(b); }
    const std::shared_ptr<const Basis>& basis() const { return basis_; }
    // Whether hello(h) needs a basis this decoder does not have.
    bool needs_basis(const Hello& h) const {
        return h.weights() && h.basis && (!basis_ || basis_->version != h.basis->version);
    }
    // The terms of the last weights frame.
    const FrameTerms& terms() const { return terms_; }
    // The grid coordinates of the last frame (delta encoding only).
    const std::vector<int32_t>& grid_positions() const { return rec_->grid_positions(); }

    // Positions of this frame (vertex_count x 3). Throws StreamError naming the frame.
    std::vector<float> frame(const FrameHeader& h, std::span<const uint8_t> payload) {
        try {
            std::vector<float> pos;
            if (h.weights()) {
                if (!weights_)
                    throw std::runtime_error("weights frame in a stream whose HELLO is not encoding=weights");
                terms_ = parse_weights(payload);
                pos.assign(size_t(basis_->vertices) * 3, 0.0f);
                for (const FrameTerm& t : terms_)
                    if (t.frame >= basis_->frames)
                        throw std::runtime_error("names source frame " + std::to_string(t.frame) + " of " +
                                                 std::to_string(basis_->frames));
                // Summed in double: spline weights reach a few units with opposite signs.
                for (size_t i = 0; i < pos.size(); ++i) {
                    double v = 0;
                    for (const FrameTerm& t : terms_) v += double(t.weight) * double(basis_->frame(t.frame)[i]);
                    pos[i] = float(v);
                }
            } else if (weights_) {
                throw std::runtime_error("positions frame in an encoding=weights stream");
            } else if (h.grid_key() || h.grid_delta()) {
                if (!rec_) throw std::runtime_error("grid frame in a stream whose HELLO is not encoding=delta");
                if (h.grid_key())
                    rec_->key(payload);
                else
                    rec_->delta(payload);
                pos = rec_->positions();
            } else {
                if (rec_) throw std::runtime_error("absolute frame in an encoding=delta stream");
                pos = decode_positions(payload);
            }
            if (vertices_ && pos.size() != size_t(vertices_) * 3)
                throw std::runtime_error("has " + std::to_string(pos.size() / 3) + " vertices, HELLO said " +
                                         std::to_string(vertices_));
            return pos;
        } catch (const StreamError&) {
            throw;
        } catch (const std::exception& e) {
            throw StreamError("motex stream: frame " + std::to_string(h.index) + ": " + e.what());
        }
    }

private:
    uint32_t vertices_ = 0;
    bool weights_ = false;
    std::shared_ptr<const Basis> basis_;
    FrameTerms terms_;
    Grid grid_;
    std::optional<GridReconstructor> rec_;
};

}   // namespace motex::proto
