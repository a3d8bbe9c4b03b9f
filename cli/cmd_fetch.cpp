// motex fetch URL --frames N -o out.pc2|out.glb|DIR [--seed S] [--cursor C]
//
// Fetches N frames from motexd, decodes every FRAME's Draco buffer, takes the faces from the
// texture's topology endpoint and writes the animation by extension (core/io/load_animation.h).
// Prints the cursor that continues after the last frame on stdout. A connection cut mid-way
// is resumed from the last CURSOR (through the texture's frames endpoint, on the same host),
// frames already received are dropped by stream index: none is lost or repeated.
#include <cstdio>
#include <cstring>
#include <memory>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "cli/output_checks.h"
#include "cli/stream_client.h"
#include "cli/stream_options.h"
#include "proto/frame_decoder.h"
#include "core/format/draco_codec.h"
#include "core/format/error.h"
#include "core/io/load_animation.h"

namespace motex::cli {

namespace {

using namespace motex::client;

struct FetchOpts : StreamArgs {
    std::string output, cursor;
    uint64_t frames = 0;
};

// The frames request: command_url, then n, encoding, seed and cursor from the options.
Url frames_url(const FetchOpts& o, Target& target) {
    Url u = command_url(o.url, Reads::Frames, target);
    if (o.frames > 0) u.set("n", std::to_string(o.frames));
    if (!o.encoding.empty()) u.set("encoding", o.encoding);
    if (!u.get("n")) throw CLI::ValidationError("--frames", "how many frames? pass --frames N (or n= in the URL)");
    set_seed(u, target, o.seed);
    if (!o.cursor.empty()) {
        if (target.kind == Endpoint::SessionStream || target.kind == Endpoint::SessionFrames)
            throw CLI::ValidationError("--cursor",
                                       "a session continues from its own state; --cursor only applies "
                                       "to texture URLs");
        u.set("cursor", o.cursor);
    }
    return u;
}

uint64_t parse_count(const std::string& s) {
    uint64_t n = 0;
    for (char c : s) {
        if (c < '0' || c > '9') throw UrlError("n=" + s + " in the URL is not a number");
        n = n * 10 + uint64_t(c - '0');
        if (n > 100000000) throw UrlError("n=" + s + " in the URL is too large");
    }
    if (n == 0) throw UrlError("n= in the URL must be at least 1");
    return n;
}

void run_fetch(const FetchOpts& o) {
    Target target;
    Url first = frames_url(o, target);
    const uint64_t n = parse_count(*first.get("n"));

    MeshSequence seq;
    std::optional<uint64_t> start_index;
    uint64_t received = 0, bytes = 0;
    std::string texture_id = target.texture;
    std::string final_cursor;
    uint64_t final_next = 0;
    ProgressBar bar(!o.quiet, ProgressBar::kTerminalOnly);

    ResumeOptions ro;
    ro.on_reconnect = [&](int attempt, const std::string& why) {
        bar.finish();   // the message on a line of its own
        std::fprintf(stderr, "motex fetch: connection lost after %llu frames (%s); resuming (attempt %d)\n",
                     (unsigned long long)received, why.c_str(), attempt);
    };
    ResumingStream* rs_ptr = nullptr;
    auto resume = [&](const std::string& cursor, uint64_t next_index) -> Url {
        if (cursor.empty() || !start_index || texture_id.empty()) return first;   // nothing to resume from yet
        Url u = first;
        u.query.clear();
        u.path = "/v1/textures/" + percent_encode(texture_id) + "/frames";
        u.set("n", std::to_string(*start_index + n - next_index));
        u.set("cursor", cursor);
        return u;
    };
    ResumingStream rs(first, resume, ro);
    rs_ptr = &rs;

    proto::FrameDecoder decoder;
    StreamCallbacks cb;
    cb.on_hello = [&](const proto::Hello& h) {
        if (seq.vertex_count == 0) {
            if (!h.texture.empty()) texture_id = h.texture;
            seq.name = texture_id;
            seq.vertex_count = h.vertices;
            seq.fps = float(h.texture_fps);
            if (!start_index) start_index = h.start_index;
            if (seq.vertex_count == 0) throw proto::StreamError("motex stream: HELLO has no vertex count");
            seq.positions.resize(size_t(n) * seq.floats_per_frame());
        } else if (h.vertices != seq.vertex_count) {
            throw proto::StreamError("motex stream: vertex count changed on reconnect");
        }
        ensure_basis(decoder, h, first);   // encoding=weights: the source frames, once per version
        decoder.hello(h);
    };
    cb.on_frame = [&](const proto::FrameHeader& h, std::span<const uint8_t> draco, size_t msg_bytes) {
        if (!start_index) throw proto::StreamError("motex stream: FRAME before HELLO");
        if (h.index < *start_index || h.index - *start_index >= n)
            throw proto::StreamError("motex stream: frame index " + std::to_string(h.index) + " outside the request [" +
                                     std::to_string(*start_index) + ", " + std::to_string(*start_index + n) + ")");
        if (h.index != *start_index + received)
            throw proto::StreamError("motex stream: frames missing before index " + std::to_string(h.index) +
                                     " (expected " + std::to_string(*start_index + received) + ")");
        const std::vector<float> pos = decoder.frame(h, draco);
        check_frame_vertices(h, pos.size(), seq.vertex_count);
        std::memcpy(seq.frame(uint32_t(received)), pos.data(), pos.size() * sizeof(float));
        ++received;
        bytes += msg_bytes;
        if (received % 64 == 0 || received == n) bar.update("fetch", double(received), double(n));
    };
    cb.on_cursor = [&](uint64_t next, std::string_view c) {
        final_cursor.assign(c);
        final_next = next;
    };
    // Done once all frames and the cursor after them are in (END normally follows).
    cb.keep_going = [&] { return !(start_index && received == n && final_next == *start_index + n); };

    StreamOutcome out = rs.run(cb);
    bar.finish();
    if (out.how == StreamEnd::Error)
        throw std::runtime_error("the server ended the stream with an error" +
                                 (out.error_code.empty() ? std::string() : " (" + out.error_code + ")") + ": " +
                                 out.error_message);
    if (out.how == StreamEnd::End && out.end_reason != proto::kEndComplete)
        throw std::runtime_error("the server ended the stream early (END " + out.end_reason + ") after " +
                                 std::to_string(received) + " of " + std::to_string(n) + " frames");
    if (received != n)
        throw std::runtime_error("got " + std::to_string(received) + " of " + std::to_string(n) + " frames");
    if (out.how == StreamEnd::End && out.end.contains("cursor") && out.end["cursor"].is_string()) {
        final_cursor = out.end["cursor"].get<std::string>();
        final_next = out.end.value("next_index", final_next);
    }
    if (final_cursor.empty() || final_next != *start_index + n)
        throw std::runtime_error("the stream did not end with a cursor after its last frame");

    Topology topo = fetch_topology(first, texture_id);
    if (topo.vertex_count != seq.vertex_count)
        throw proto::StreamError("the topology of " + texture_id + " has " + std::to_string(topo.vertex_count) +
                                 " vertices, the frames have " + std::to_string(seq.vertex_count));
    std::string version = rs_ptr->hello() ? rs_ptr->hello()->version : std::string{};
    if (!topo.version.empty() && !version.empty() && topo.version != version)
        throw std::runtime_error("the texture changed while fetching (topology version " + topo.version +
                                 ", frames version " + version + "); try again");
    seq.triangles = std::move(topo.triangles);
    seq.frame_count = uint32_t(n);
    save_animation(seq, o.output);
    if (!o.quiet)
        std::fprintf(stderr, "motex fetch: %llu frames of %s (%u vertices, %.1f KiB of stream) from %s%s -> %s\n",
                     (unsigned long long)n, texture_id.c_str(), seq.vertex_count, double(bytes) / 1024.0,
                     first.origin().c_str(),
                     rs.reconnects() ? (", " + std::to_string(rs.reconnects()) + " reconnect(s)").c_str() : "",
                     o.output.c_str());
    std::printf("%s\n", final_cursor.c_str());
    std::fflush(stdout);
}

}   // namespace

void add_fetch(CLI::App& app) {
    auto o = std::make_shared<FetchOpts>();
    auto* cmd = add_stream_command(
        app, "fetch", "Fetch N frames from a motexd server and write them as an animation",
        R"(URL: http://HOST:PORT/v1/textures/ID (fetches ID/frames?n=N&seed=S), a full .../frames?... URL, a
.../v1/textures/ID/stream?... URL (read through the frames endpoint with the same seed and cursor,
without pacing) or a session's .../v1/sessions/SID/stream URL.
Prints the cursor after the last frame on stdout (pass it to --cursor to continue).
A dropped connection is resumed from the last cursor; no frame is lost or repeated.)",
        Reads::Frames, *o);
    cmd->add_option("-n,--frames", o->frames, "number of frames (default: n= of the URL)")
        ->check(CLI::Range(uint64_t(1), uint64_t(100000000)));
    cmd->add_option("-o,--output", o->output, "x.pc2, x.glb, or a folder for OBJ frames (DIR/ or no extension)")
        ->required()
        ->check(animation_output());
    cmd->add_option("--cursor", o->cursor, "continue from a cursor instead of starting fresh");
    add_stream_flags(cmd, *o, "no progress on stderr");
    cmd->callback([o] {
        try {
            run_fetch(*o);
        } catch (const HttpError& e) {
            throw std::runtime_error(e.what());
        }
    });
}

}   // namespace motex::cli
