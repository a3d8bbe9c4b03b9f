// Helpers shared by the router's resource files (routes.cpp, textures_api.cpp, sessions_api.cpp,
// uploads.cpp, frames_response.cpp): parameter parsing into typed values and JSON bodies.
#pragma once
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "core/runtime/cursor.h"
#include "core/runtime/morph_cache.h"
#include "core/runtime/player.h"
#include "proto/hello.h"
#include "server/httplib_fwd.h"
#include "server/library.h"

namespace motex::server {

std::string dump(const nlohmann::json& j);

// The texture fields of GET /v1/textures and its items.
nlohmann::json texture_summary(const Entry& e);

// encoding=draco (default) | delta | weights. Delta frames need a texture built with a grid.
proto::FrameEncoding encoding_param(const httplib::Request& req, const Entry& e);
// cursor= parameter -> Cursor checked against the texture version.
std::optional<Cursor> cursor_param(const httplib::Request& req, const MotionTexture& tex);
// A cursor's text -> Cursor checked against the texture version; 400 naming `param` otherwise.
Cursor parse_cursor(const std::string& text, const MotionTexture& tex, const std::string& param);
// seed= parameter; without one, a seed from the kernel's CSPRNG (reported in HELLO and
// X-Motex-Seed, so the run can be replayed), so clients that omit it play different sequences.
uint64_t seed_param(const httplib::Request& req);

// A player from `cursor` if given, else from `seed`; a cursor that does not fit is a 400.
std::shared_ptr<Player> make_player(std::shared_ptr<const MotionTexture> tex, std::shared_ptr<MorphCache> cache,
                                    const std::optional<Cursor>& cursor, uint64_t seed);

uint32_t frames_per_second(double fps);

// The request body as a JSON object ({} when empty); 400 otherwise.
nlohmann::json parse_body(const httplib::Request& req);
// An unsigned 64-bit field given as a number or a decimal string; `fallback` when absent.
uint64_t json_u64(const nlohmann::json& j, const std::string& name, uint64_t fallback);

// Live streams' `batch` (frames per write, 1..kMaxBatch; StreamPlan::batch): 400 outside.
inline constexpr int64_t kMaxBatch = 8;
uint32_t batch_param(const httplib::Request& req);

// The HELLO of a stream of `e` from `start` (proto/hello.h); the caller adds session/count.
proto::Hello stream_hello(const Entry& e, const Cursor& start, uint64_t seed, double fps,
                          proto::FrameEncoding encoding);
// The basis a weights stream of `e` names (GET /v1/textures/{id}/basis?version=V).
proto::BasisRef basis_ref(const Entry& e);

}   // namespace motex::server
