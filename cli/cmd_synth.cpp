// motex synth FILE.mtex --frames N --seed S -o OUT (.pc2, .glb, or a folder of OBJ frames)
//
// .pc2 / OBJ frames: in the mesh's local space by default (--space, core/io/export_space.h).
// .glb: the texture's source frames as morph targets and the output as a weights animation
// (core/io/gltf_weights_writer.h), so its size grows with the clip, not with N.
// --loop: exactly N frames, ending on a transition into the output's own first frame (below).
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <set>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "cli/output_checks.h"
#include "core/format/error.h"
#include "core/io/export_space.h"
#include "core/io/gltf_weights_writer.h"
#include "core/io/load_animation.h"
#include "core/runtime/frame_terms.h"
#include "core/runtime/morph.h"
#include "core/runtime/playback_params.h"
#include "core/runtime/player.h"

namespace motex::cli {

namespace {

// The frames written: terms always (GLB), positions when the output needs them.
struct Output {
    uint32_t frame_count = 0;
    size_t per = 0;
    bool positions_needed = false;
    std::vector<FrameTerms> terms;
    std::vector<uint32_t> source;   // source frame or kNoFrame, per output frame
    std::vector<float> positions;

    void put(size_t k, const PlayedFrame& p) {
        if (terms.size() <= k) terms.resize(k + 1), source.resize(k + 1);
        terms[k] = p.terms;   // the player fills them for every frame
        source[k] = p.source_frame;
        if (positions_needed) {
            if (positions.size() < (k + 1) * per) positions.resize((k + 1) * per);
            std::memcpy(positions.data() + k * per, p.positions, per * sizeof(float));
        }
    }
    void resize(size_t n) {
        terms.resize(n), source.resize(n);
        if (positions_needed) positions.resize(n * per);
    }
};

// --loop: exactly N frames, and the frame after the last is output frame 0 (source frame s0),
// reached the way playback reaches an on-demand landing (the returned cursor plays it next).
// A loop point is a source frame o[i] of the walk near the end: from it an on-demand transition
// to s0 of N - i steps ends the output at exactly N. The planner picks one length per frame,
// tempo-matched, so i + its length is the same all along a run of normal steps (the landings
// cluster, and most N are missed). So the length is set to N - i, as the cursor of an on-demand
// transition (Player checks it as any other), when that length is feasible and within the
// texture's morph limits (the measures the planner uses, relaxed as the planner relaxed them
// for this loop point) and within the texture's on-demand cap (Player refuses the cursor
// otherwise); of those, the one nearest the planner's own length, latest i first. None:
// UsageError naming the planner's nearest lengths.
Cursor close_loop(const std::shared_ptr<const MotionTexture>& tex, const std::shared_ptr<MorphCache>& cache,
                  const std::deque<std::pair<size_t, Cursor>>& before, Output& out, size_t n) {
    if (out.source[0] == kNoFrame)
        throw UsageError(
            "--loop: the output starts inside a transition (a --cursor mid-transition); start at a source frame");
    const uint32_t s0 = out.source[0];
    if (!tex->playable(s0)) throw UsageError("--loop: the first frame is not playable, nothing can land on it");
    if (n < 2) throw UsageError("--loop needs at least 2 output frames");
    const PlaybackParams params = playback_params(*tex);
    const FrameView src{tex->positions().data(), tex->frame_count(), tex->vertex_count()};
    std::set<size_t> lengths;   // the planner's own loop lengths (for the error)
    struct Candidate {
        size_t i = 0;
        const Cursor* at = nullptr;   // before output frame i
        Transition planned;           // what the planner plays from o[i]
        size_t off = 0;               // |N - i - its steps|
    };
    std::vector<Candidate> candidates;   // latest i first
    for (auto it = before.rbegin(); it != before.rend(); ++it) {
        const size_t i = it->first;
        if (i == 0 || out.source[i] == kNoFrame) continue;
        const Transition t = plan_on_demand(*tex, out.source[i], s0);
        lengths.insert(i + t.steps);
        if (n - i <= params.limits.max_steps)
            candidates.push_back({i, &it->second, t, t.steps > n - i ? t.steps - (n - i) : (n - i) - t.steps});
    }
    std::stable_sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) { return a.off < b.off; });
    for (const Candidate& cand : candidates) {
        Transition t = cand.planned;
        if (cand.off > 0) {
            // The limits the planner met: when no length kept the tempo it dropped that measure
            // (plan_on_demand's fallback), and so may this length.
            MorphLimits limits = params.limits;
            if (!measure(src, t, limits).within_limits) limits.speed_band = 0;
            t.steps = uint16_t(n - cand.i);
            if (!feasible(src, t) || !measure(src, t, limits).within_limits) continue;
        }
        // Frame i as the plain walk plays it, then the transition: the state Player::decide_after
        // leaves when it starts an on-demand transition.
        Player first(tex, cache, *cand.at);
        out.resize(n);
        out.put(cand.i, first.next());
        Cursor c = first.cursor();
        c.transition = t;
        c.frame = t.steps == 1 ? s0 : t.from;
        c.step = t.steps == 1 ? 0 : 1;
        c.flags = uint8_t(kCursorOnDemand | (t.steps == 1 ? kCursorCutLanding : 0));
        c.run = 0;
        c.pending = kNoFrame;
        std::unique_ptr<Player> p;
        try {
            p = std::make_unique<Player>(tex, cache, c);
        } catch (const CursorError&) {   // longer than this texture's on-demand cap (large meshes)
            continue;
        }
        for (size_t k = cand.i + 1; k < n; ++k) out.put(k, p->next());
        if (Player(tex, cache, p->cursor()).next().source_frame != s0)
            throw std::logic_error("--loop: the transition did not land on the first frame");
        return p->cursor();
    }
    const auto above = lengths.upper_bound(n);
    std::string near;
    if (above != lengths.begin()) near = "-n " + std::to_string(*std::prev(above));
    if (above != lengths.end()) near += (near.empty() ? "-n " : " or -n ") + std::to_string(*above);
    throw UsageError("--loop: no transition into the first frame (source frame " + std::to_string(s0) +
                     ") ends this walk at exactly " + std::to_string(n) + " frames within the texture's morph limits" +
                     (near.empty() ? std::string() : "; " + near + " does"));
}

bool is_glb(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext == ".glb";
}

}   // namespace

void add_synth(CLI::App& app) {
    struct Opts {
        std::string file, output, seed = "0", cursor, space = "local";
        uint64_t frames = 0;
        bool print_cursor = false, loop = false, no_normals = false, quiet = false;
    };
    auto o = std::make_shared<Opts>();
    auto* cmd = app.add_subcommand("synth", "Synthesize N frames of new animation");
    cmd->add_option("FILE", o->file, ".mtex file")->required();
    cmd->add_option("-n,--frames", o->frames, "frames to synthesize")->required()->check(CLI::Range(1, 10000000));
    cmd->add_option("--seed", o->seed, "random seed (same seed, same frames)")->capture_default_str();
    cmd->add_option("--cursor", o->cursor, "resume from a cursor instead of starting fresh");
    cmd->add_option("-o,--output", o->output,
                    "x.pc2, x.glb (morph targets + weights animation), or a folder for OBJ frames (DIR/ or "
                    "no extension)")
        ->required()
        ->check(animation_output());
    cmd->add_flag("--print-cursor", o->print_cursor, "print the cursor that continues after the last frame");
    cmd->add_flag(
        "--loop", o->loop,
        "exactly N frames ending on a transition into the first frame, so the output can repeat (the frame after the "
        "last is the first); an error names the nearest N that work when this one cannot");
    cmd->add_option("--space", o->space,
                    ".pc2 / OBJ frames: local (the mesh's own space: a glTF source's node transform left to the "
                    "object, as motex export-base writes the base mesh) or world (the texture's positions, as "
                    "motexd streams them); the same without a node transform. A .glb is world space")
        ->check(CLI::IsMember({"local", "world"}))
        ->capture_default_str();
    cmd->add_flag("-q,--quiet", o->quiet, "no progress bar (there is none when stderr is not a terminal)");
    cmd->add_flag("--no-normals", o->no_normals,
                  ".glb: leave out vertex normals (a quarter smaller: int8 normal targets are 4 bytes per vertex, "
                  "positions 12; viewers shade flat)");
    cmd->callback([o] {
        auto tex = MotionTexture::open(o->file);
        auto cache = std::make_shared<MorphCache>();
        std::unique_ptr<Player> player = o->cursor.empty()
            ? std::make_unique<Player>(tex, cache, parse_seed(o->seed, "--seed"))
            : std::make_unique<Player>(tex, cache, decode_cursor(o->cursor));
        const bool glb = is_glb(o->output);
        const size_t n = size_t(o->frames);
        Output out;
        out.frame_count = tex->frame_count();
        out.per = size_t(tex->vertex_count()) * 3;
        out.positions_needed = !glb;
        out.terms.reserve(n), out.source.reserve(n);
        if (!glb) out.positions.reserve(n * out.per);
        // --loop may replace the last frames from a loop point: keep the cursors before them.
        const size_t window = size_t(playback_params(*tex).limits.max_steps) + 1;
        std::deque<std::pair<size_t, Cursor>> before;
        ProgressBar bar(!o->quiet, ProgressBar::kTerminalOnly);
        for (size_t i = 0; i < n; ++i) {
            if (i % 256 == 0) bar.update("synth", double(i), double(n));
            if (o->loop && i + window >= n) before.emplace_back(i, player->cursor());
            out.put(i, player->next());
        }
        bar.update("synth", double(n), double(n));
        const Cursor end = o->loop ? close_loop(tex, cache, before, out, n) : player->cursor();

        bar.update("write", 0, 1);
        if (glb) {
            GlbOptions options;
            options.normals = !o->no_normals;
            write_weights_glb(o->output, *tex, out.terms, options);
        } else {
            MeshSequence seq;
            seq.name = tex->name();
            seq.fps = tex->fps();
            seq.vertex_count = tex->vertex_count();
            seq.frame_count = uint32_t(out.terms.size());
            seq.triangles.assign(tex->triangles().begin(), tex->triangles().end());
            seq.positions = std::move(out.positions);
            to_export_space(*tex, parse_export_space(o->space), seq.positions);   // README "Blender"
            save_animation(seq, o->output);
        }
        bar.update("write", 1, 1);
        bar.finish();
        if (o->print_cursor) std::printf("%s\n", encode_cursor(end).c_str());
    });
}

}   // namespace motex::cli
