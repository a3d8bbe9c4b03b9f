// FRAME payloads -> positions, for both encodings (STREAM.md "Frame encodings"): give it each
// HELLO and every FRAME of a connection in order. Shared by the `motex` CLI, tests and benches.
// Header-only over core's Draco codecs (link motex_core).
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/format/draco_codec.h"
#include "core/format/grid_codec.h"
#include "proto/hello.h"
#include "proto/stream.h"

namespace motex::proto {

class FrameDecoder {
public:
    // A new connection's HELLO: its encoding, grid and vertex count. Throws StreamError.
    // A reconnect on the same grid keeps the reconstruction: a resumed stream starts with a key,
    // but when that key repeats a frame the client already has (and drops), the deltas after it
    // continue from the frame the client holds, which is the same frame.
    void hello(const Hello& h) {
        if (h.encoding == kEncodingDelta) {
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
    // The grid coordinates of the last frame (delta encoding only).
    const std::vector<int32_t>& grid_positions() const { return rec_->grid_positions(); }

    // Positions of this frame (vertex_count x 3). Throws StreamError naming the frame.
    std::vector<float> frame(const FrameHeader& h, std::span<const uint8_t> payload) {
        try {
            std::vector<float> pos;
            if (h.grid_key() || h.grid_delta()) {
                if (!rec_) throw std::runtime_error("grid frame in a stream whose HELLO is not encoding=delta");
                if (h.grid_key()) rec_->key(payload);
                else rec_->delta(payload);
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
    Grid grid_;
    std::optional<GridReconstructor> rec_;
};

}  // namespace motex::proto
