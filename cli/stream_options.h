// What `motex fetch` and `motex play` share on their command lines: the URL they request, the
// options both take (--seed, refused on a session URL; --encoding; -q), and the check that a
// decoded frame has the vertex count its HELLO announced.
#pragma once
#include <CLI/CLI.hpp>
#include <cstddef>
#include <cstdint>
#include <string>

#include "cli/stream_client.h"
#include "proto/stream.h"

namespace motex::cli {

// What a command reads: `fetch` a frames body, `play` a live stream.
enum class Reads { Frames, Stream };

// The request URL of a command for any motexd URL it is given (sets `target` to what `url` names):
// a texture URL gets /frames or /stream appended; fetch reads a stream URL through the matching
// frames endpoint (same seed and cursor, unpaced: fps dropped); play refuses a frames URL. Not a
// motexd URL: client::UrlError listing the accepted forms.
client::Url command_url(const std::string& url, Reads reads, client::Target& target);

// What both commands read from their command lines; FetchOpts and PlayOpts add their own.
struct StreamArgs {
    std::string url, seed, encoding;
    bool quiet = false;
};

// The subcommand `name` with its footer and the URL positional, whose help names the URL forms
// `reads` accepts (as command_url). The caller adds its own options, then add_stream_flags.
CLI::App* add_stream_command(CLI::App& app, const std::string& name, const std::string& description,
                             const std::string& footer, Reads reads, StreamArgs& args);

// --seed, --encoding draco|delta|weights and -q,--quiet (`quiet_help`: what -q silences).
void add_stream_flags(CLI::App* cmd, StreamArgs& args, const std::string& quiet_help);

// Sets seed= of a texture request from --seed (nothing when `seed` is empty); a session has its
// own seed, so --seed on a session URL is a CLI::ValidationError.
void set_seed(client::Url& u, const client::Target& target, const std::string& seed);

// A decoded frame of `floats` floats must have `vertices` vertices: proto::StreamError otherwise.
void check_frame_vertices(const proto::FrameHeader& h, size_t floats, uint32_t vertices);

}   // namespace motex::cli
