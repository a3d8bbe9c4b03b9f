#include "core/offline/build.h"

#include <atomic>
#include <chrono>
#include <functional>

#include "core/format/grid_codec.h"
#include "core/runtime/motion_stats.h"
#include "core/runtime/playback_params.h"
#include "core/offline/job_threads.h"
#include "core/offline/transition_graph.h"

namespace motex {

nlohmann::json to_json(const BuildParams& p) {
    const CostParams& c = p.cost;
    const TransitionParams& t = p.transitions;
    return {{"cost",
             {{"position_weight", c.position_weight},
              {"velocity_weight", c.velocity_weight},
              {"acceleration_weight", c.acceleration_weight},
              {"reversal_weight", c.reversal_weight},
              {"reversal_share", c.reversal_share},
              {"moving_threshold", c.moving_threshold}}},
            {"transitions",
             {{"mode", to_string(t.mode)},
              {"spacing", t.spacing},
              {"max_choices", t.max_choices},
              {"max_locations", t.max_locations},
              {"min_jump", t.min_jump},
              {"accel_budget", t.accel_budget},
              {"flip_margin", t.flip_margin},
              {"max_steps", t.max_steps},
              {"leave_probability", t.leave_probability}}},
            {"draco", {{"quantization_bits", p.draco.quantization_bits}, {"speed", p.draco.speed}}},
            {"grid_error", p.grid_error},
            {"threads", p.threads}};
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Runs encode(f) for every source frame on `threads` threads; reports `stage` progress.
std::vector<std::vector<uint8_t>> encode_each(uint32_t count, int threads, const char* stage,
                                              const ProgressFn& progress,
                                              const std::function<std::vector<uint8_t>(uint32_t)>& encode) {
    std::vector<std::vector<uint8_t>> out(count);
    std::atomic<uint32_t> next{0}, done{0};
    JobThreads job(threads);
    job.run([&] {
        // An exception from encode or the callback fails the job (JobThreads::run).
        for (uint32_t f; !job.stopped() && (f = next++) < count;) {
            out[f] = encode(f);
            if (progress && !progress(stage, ++done, count)) job.cancel();
        }
    });
    return out;
}

}   // namespace

MtexContents build_texture(const MeshSequence& seq, const BuildParams& params, const ProgressFn& progress) {
    validate(seq, seq.name.empty() ? "input" : seq.name);
    const auto t0 = std::chrono::steady_clock::now();
    FrameView src{seq.positions.data(), seq.frame_count, seq.vertex_count};
    const MotionStats stats = source_stats(src);

    auto t = std::chrono::steady_clock::now();
    CostMatrix cost = compute_cost_matrix(seq, params.cost, params.threads, progress);
    const double cost_seconds = seconds_since(t);

    t = std::chrono::steady_clock::now();
    const TransitionParams& tp = params.transitions;
    const MorphLimits limits = morph_limits(stats, tp.accel_budget, tp.flip_margin, tp.max_steps);
    TransitionGraph graph = select_transitions(src, cost, tp, limits, progress);
    const double transition_seconds = seconds_since(t);

    t = std::chrono::steady_clock::now();
    // The metadata is written last, from what the build measured.
    MtexContents m{.frame_count = seq.frame_count,
                   .vertex_count = seq.vertex_count,
                   .fps = seq.fps,
                   .triangles = seq.triangles,
                   .positions = seq.positions,
                   .cost = std::move(cost.values),
                   .transitions = std::move(graph.transitions),
                   .playable = std::move(graph.playable),
                   .encoded_frames = encode_each(seq.frame_count, params.threads, "encode", progress, [&](uint32_t f) {
                       return encode_frame(seq.frame(f), seq.vertex_count, params.draco);
                   })};
    Grid grid;
    if (params.grid_error > 0) {
        // Delta frames: every frame on one grid, keys and f -> f + 1 steps pre-encoded.
        const Bounds b = bounds(seq);
        grid = grid_for(b.min, b.diagonal(), params.grid_error);
        std::vector<int32_t> q(seq.positions.size());
        for (uint32_t f = 0; f < seq.frame_count; ++f)
            grid.quantize(seq.frame(f), seq.vertex_count, q.data() + f * seq.floats_per_frame());
        const auto at = [&](uint32_t f) { return q.data() + f * seq.floats_per_frame(); };
        m.grid_keys = encode_each(seq.frame_count, params.threads, "encode keys", progress, [&](uint32_t f) {
            return encode_grid_frame(at(f), seq.vertex_count, params.draco.speed);
        });
        m.grid_steps = encode_each(seq.frame_count, params.threads, "encode deltas", progress, [&](uint32_t f) {
            if (f + 1 >= seq.frame_count) return std::vector<uint8_t>{};
            return encode_grid_delta(at(f), at(f + 1), seq.vertex_count, params.draco.speed);
        });
    }
    m.encoded_topology = encode_topology(seq.frame(0), seq.vertex_count, seq.triangles, params.draco);
    m.uv0 = seq.uv0;   // a glTF source's surface, for GLB exports
    m.material = seq.material;
    m.node_transform = seq.node_transform;   // positions stay world space; exports may undo it
    const double encode_seconds = seconds_since(t);

    PlaybackParams playback;
    playback.mode = tp.mode;
    playback.limits = limits;
    playback.leave_probability = graph.leave_probability;

    uint32_t playable = 0, synthesized = 0, cuts = 0, splines = 0, blends = 0, braked = 0, retraces = 0;
    for (uint8_t p : m.playable) playable += p;
    for (const Transition& x : m.transitions) {
        synthesized += x.steps - 1;
        cuts += x.kind == TransitionKind::Cut;
        splines += x.kind == TransitionKind::Spline;
        blends += x.kind == TransitionKind::Blend;
        braked += x.kind == TransitionKind::Braked;
        retraces += x.kind == TransitionKind::Retrace;
    }
    size_t encoded_bytes = 0, key_bytes = 0, step_bytes = 0;
    for (const auto& e : m.encoded_frames) encoded_bytes += e.size();
    for (const auto& e : m.grid_keys) key_bytes += e.size();
    for (const auto& e : m.grid_steps) step_bytes += e.size();
    const double vertex_frames = double(seq.frame_count) * seq.vertex_count;

    m.metadata = {
        {"name", seq.name},
        {"fps", seq.fps},
        {"frame_count", seq.frame_count},
        {"vertex_count", seq.vertex_count},
        {"face_count", seq.triangles.size() / 3},
        {"params", to_json(params)},
        {"playback", to_json(playback)},
        {"draco",
         {{"quantization_bits", params.draco.quantization_bits},
          {"speed", params.draco.speed},
          {"method", "point_cloud_sequential"}}},
        {"stats",
         {{"diagonal", stats.diagonal},
          {"rms_step", stats.rms_step},
          {"moving_speed", stats.moving_speed},
          {"source_max_accel", stats.max_accel},
          {"source_max_flip_share", stats.max_flip_share},
          {"transitions", m.transitions.size()},
          {"locations", graph.locations},
          {"cuts", cuts},
          {"splines", splines},
          {"blends", blends},
          {"braked", braked},
          {"retraces", retraces},
          {"synthesized_frames", synthesized},
          {"candidates_planned", graph.candidates_planned},
          {"candidates_rejected", graph.rejected},
          {"forced_over_limits", graph.forced_over_limits},
          {"playable_frames", playable},
          {"encoded_bytes", encoded_bytes},
          {"bits_per_vertex", vertex_frames > 0 ? 8.0 * double(encoded_bytes) / vertex_frames : 0.0},
          {"delta_bits_per_vertex",
           seq.frame_count > 1 ? 8.0 * double(step_bytes) / (vertex_frames - seq.vertex_count) : 0.0},
          {"key_bits_per_vertex", vertex_frames > 0 ? 8.0 * double(key_bytes) / vertex_frames : 0.0},
          {"cost_matrix_seconds", cost_seconds},
          {"transition_seconds", transition_seconds},
          {"encode_seconds", encode_seconds},
          {"build_seconds", seconds_since(t0)}}},
    };
    // How playback gets back from the end of a one-shot clip (a long morph reads as a pause).
    nlohmann::json way_back = nlohmann::json::array();
    for (const Transition& x : m.transitions)
        if (x.from + 1 == seq.frame_count)
            way_back.push_back({{"landing", x.landing}, {"steps", x.steps}, {"kind", to_string(x.kind)}});
    m.metadata["stats"]["loop"] = graph.loop;
    m.metadata["stats"]["way_back"] = way_back;
    m.metadata["stats"]["walk"] = {
        {"leave_probability", graph.leave_probability},      {"coverage", graph.walk.coverage},
        {"worst_stretch", graph.walk.worst_stretch},         {"worst_stretch_start", graph.walk.worst_start},
        {"synthesized_share", graph.walk.synthesized_share}, {"surprise_per_1000_frames", graph.walk.surprise},
        {"periodic_runs", graph.walk.periodic_runs},         {"rarest_frame", graph.walk.rarest},
        {"rarest_visits", graph.walk.rarest_visits}};
    if (grid.valid()) m.metadata["grid"] = grid.to_json();
    return m;
}

}   // namespace motex
