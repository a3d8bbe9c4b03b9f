#include "cli/stream_options.h"

#include "cli/commands.h"

namespace motex::cli {

using client::Endpoint;

client::Url command_url(const std::string& url, Reads reads, client::Target& target) {
    client::Url u = client::parse_url(url);
    target = client::classify(u);
    const bool frames = reads == Reads::Frames;
    const char* endpoint = frames ? "frames" : "stream";
    switch (target.kind) {
        case Endpoint::Texture: u.path = client::with_endpoint(u.path, endpoint); break;
        case Endpoint::TextureStream:
        case Endpoint::SessionStream:
            if (frames) {
                u.path = client::with_endpoint(u.path, endpoint);
                u.erase("fps");
            }
            break;
        case Endpoint::TextureFrames:
        case Endpoint::SessionFrames:
            if (!frames)
                throw client::UrlError("'" + url +
                                       "' is a frames URL; play needs a live stream (.../stream) or a texture URL "
                                       "(use `motex fetch` for frames)");
            break;
        case Endpoint::Other:
            throw client::UrlError("'" + url + "' is not a motexd " + (frames ? "texture" : "stream") +
                                   " URL: expected http://HOST:PORT/v1/textures/ID" +
                                   (frames ? ", .../v1/textures/ID/frames" : "") +
                                   ", .../v1/textures/ID/stream or .../v1/sessions/SID/stream");
    }
    return u;
}

CLI::App* add_stream_command(CLI::App& app, const std::string& name, const std::string& description,
                             const std::string& footer, Reads reads, StreamArgs& args) {
    auto* cmd = app.add_subcommand(name, description);
    cmd->footer(footer);
    cmd->add_option("URL", args.url,
                    reads == Reads::Frames ? "motexd texture, frames or stream URL" : "motexd texture or stream URL")
        ->required();
    return cmd;
}

void add_stream_flags(CLI::App* cmd, StreamArgs& args, const std::string& quiet_help) {
    // Without --seed the server draws one (reported in HELLO `seed` and X-Motex-Seed).
    cmd->add_option("--seed", args.seed, "random seed (decimal u64; default: one the server draws)");
    cmd->add_option("--encoding", args.encoding,
                    "frame encoding on the wire: draco (absolute), delta (grid deltas) or weights "
                    "(terms of the source frames, fetched once from the texture's basis)")
        ->check(CLI::IsMember({"draco", "delta", "weights"}));
    cmd->add_flag("-q,--quiet", args.quiet, quiet_help);
}

void set_seed(client::Url& u, const client::Target& target, const std::string& seed) {
    if (seed.empty()) return;
    if (target.kind == Endpoint::SessionStream || target.kind == Endpoint::SessionFrames)
        throw CLI::ValidationError("--seed", "a session has its own seed; --seed only applies to texture URLs");
    u.set("seed", std::to_string(parse_seed(seed, "--seed")));
}

void check_frame_vertices(const proto::FrameHeader& h, size_t floats, uint32_t vertices) {
    if (floats != size_t(vertices) * 3)
        throw proto::StreamError("motex stream: frame " + std::to_string(h.index) + " has " +
                                 std::to_string(floats / 3) + " vertices, HELLO said " + std::to_string(vertices));
}

}   // namespace motex::cli
