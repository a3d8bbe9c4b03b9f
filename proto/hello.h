// The HELLO message (proto/STREAM.md "HELLO"): what a stream plays and how its FRAME payloads
// are encoded. The server builds one (server/frames_response.cpp) and clients read one
// (cli/stream_client.h, proto/frame_decoder.h) through this struct instead of string keys.
//
// The JSON is the wire form. to_json() writes the same fields with the same types as the
// hand-built objects it replaced (nlohmann orders keys, so the bytes are identical); from_json()
// ignores fields it does not know, so a newer server's HELLO still reads, and missing fields keep
// their defaults (a HELLO is informative except for the encoding and its grid or basis).
#pragma once
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "core/format/grid_codec.h"
#include "proto/stream.h"

namespace motex::proto {

// Where a weights stream's basis is (GET /v1/textures/{id}/basis): the source frames that its
// FRAMEs' terms weigh. A client fetches it once per version and keeps it.
struct BasisRef {
    std::string url;       // "/v1/textures/ID/basis?version=V" (on the same server)
    std::string version;   // texture version; the basis is immutable for it
    uint32_t frames = 0;   // basis frames (= source frames)
    bool operator==(const BasisRef&) const = default;
};

struct Hello {
    uint32_t proto = kVersion;
    std::string texture;   // texture id
    std::string version;   // texture version (content hash)
    uint32_t frames = 0;   // source frames of the texture
    uint32_t vertices = 0;
    double texture_fps = 30;              // the texture's own rate
    double fps = 30;                      // this stream's rate (pacing of live streams)
    uint32_t batch = 1;                   // live streams: frames per write (the later ones early)
    uint64_t seed = 0;                    // a decimal string on the wire (64 bits do not fit a JS number)
    uint64_t start_index = 0;             // stream index of the first FRAME
    std::optional<std::string> session;   // session streams only
    std::optional<int64_t> count;         // frames?n=N only: N
    std::string encoding = kEncodingDraco;
    std::optional<Grid> grid;               // encoding=delta only
    std::optional<BasisRef> basis;          // encoding=weights only
    bool basis_stream = false;              // the basis resource itself ("basis": true)
    std::optional<std::string> precision;   // basis resource: "stored" | "exact"

    bool delta() const { return encoding == kEncodingDelta; }
    bool weights() const { return encoding == kEncodingWeights; }

    nlohmann::json to_json() const {
        nlohmann::json j = {{"proto", proto},      {"texture", texture},           {"version", version},
                            {"frames", frames},    {"vertices", vertices},         {"texture_fps", texture_fps},
                            {"fps", fps},          {"seed", std::to_string(seed)}, {"start_index", start_index},
                            {"encoding", encoding}};
        if (batch > 1) j["batch"] = batch;
        if (session) j["session"] = *session;
        if (count) j["count"] = *count;
        if (grid) j["grid"] = grid->to_json();
        if (basis)
            j["basis"] = {{"url", basis->url}, {"version", basis->version}, {"frames", basis->frames}};
        else if (basis_stream)
            j["basis"] = true;
        if (precision) j["precision"] = *precision;
        return j;
    }

    std::string dump() const { return to_json().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }

    // An unsigned integer field: `fallback` when absent. nlohmann's get<unsigned>() of 2e19, -1.5
    // or 1e300 is a float-to-integer conversion out of range (undefined behaviour; fuzz_stream
    // found it): anything but an integer in T's range throws.
    template <class T>
    static T unsigned_field(const nlohmann::json& j, const char* key, T fallback) {
        static_assert(std::is_unsigned_v<T>);
        const auto it = j.find(key);
        if (it == j.end()) return fallback;
        if (it->is_number_unsigned()) {
            const uint64_t v = it->template get<uint64_t>();
            if (v <= std::numeric_limits<T>::max()) return T(v);
        }
        throw std::runtime_error(std::string(key) + " is not an unsigned " + std::to_string(sizeof(T) * 8) +
                                 "-bit integer");   // from_json says which part of the HELLO
    }

    // Throws StreamError when a field has the wrong type or encoding=delta has no valid grid.
    static Hello from_json(const nlohmann::json& j) {
        if (!j.is_object()) throw StreamError("motex stream: HELLO is not a JSON object");
        Hello h;
        try {
            h.proto = unsigned_field(j, "proto", uint32_t(kVersion));
            h.texture = j.value("texture", std::string{});
            h.version = j.value("version", std::string{});
            h.frames = unsigned_field(j, "frames", 0u);
            h.vertices = unsigned_field(j, "vertices", 0u);
            h.texture_fps = j.value("texture_fps", 30.0);
            h.fps = j.value("fps", 30.0);
            h.batch = unsigned_field(j, "batch", 1u);
            if (j.contains("seed")) {
                const auto& s = j["seed"];
                if (s.is_string())
                    h.seed = std::stoull(s.get<std::string>());
                else if (s.is_number_unsigned())
                    h.seed = s.get<uint64_t>();
            }
            h.start_index = unsigned_field(j, "start_index", uint64_t(0));
            if (j.contains("session") && j["session"].is_string()) h.session = j["session"].get<std::string>();
            if (j.contains("count") && j["count"].is_number_integer()) h.count = j["count"].get<int64_t>();
            h.encoding = j.value("encoding", std::string(kEncodingDraco));
            if (j.contains("basis") && j["basis"].is_boolean()) h.basis_stream = j["basis"].get<bool>();
            if (j.contains("precision") && j["precision"].is_string()) h.precision = j["precision"].get<std::string>();
        } catch (const std::exception& e) {
            throw StreamError(std::string("motex stream: HELLO has a malformed field: ") + e.what());
        }
        if (h.delta()) {
            try {
                h.grid = Grid::from_json(j.at("grid"));
            } catch (const std::exception& e) {
                throw StreamError(std::string("motex stream: HELLO has no valid grid for encoding=delta: ") + e.what());
            }
        }
        if (h.weights()) {
            try {
                const auto& b = j.at("basis");
                BasisRef r;
                r.url = b.at("url").get<std::string>();
                r.version = b.at("version").get<std::string>();
                if (!b.contains("frames")) throw std::runtime_error("basis has no frames");
                r.frames = unsigned_field(b, "frames", 0u);
                if (r.frames == 0) throw std::runtime_error("basis has 0 frames");
                h.basis = std::move(r);
            } catch (const std::exception& e) {
                throw StreamError(std::string("motex stream: HELLO has no valid basis for encoding=weights: ") +
                                  e.what());
            }
        }
        return h;
    }
};

}   // namespace motex::proto
