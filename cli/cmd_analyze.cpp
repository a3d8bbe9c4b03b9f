// motex analyze FILE.mtex --frames N --seed S [--seed S2 ...] [--json]
#include <cstdio>

#include "cli/commands.h"
#include "cli/progress_bar.h"
#include "core/tools/analysis.h"

namespace motex::cli {

void add_analyze(CLI::App& app) {
    struct Opts {
        std::string file;
        std::vector<std::string> seeds{"1"};
        uint64_t frames = 2000;
        bool json = false, loop = false, quiet = false;
    };
    auto o = std::make_shared<Opts>();
    auto* cmd = app.add_subcommand("analyze", "Quality figures of synthesized playback, relative to the source");
    cmd->add_option("FILE", o->file, ".mtex file")->required();
    cmd->add_option("-n,--frames", o->frames, "frames to play per seed")
        ->capture_default_str()
        ->check(CLI::Range(3, 10000000));
    cmd->add_option("--seed", o->seeds, "seeds (repeat or comma-separate for several)")
        ->delimiter(',')
        ->capture_default_str();
    cmd->add_flag("--loop", o->loop, "also report the naive loop of the source, for comparison");
    cmd->add_flag("--json", o->json, "machine-readable output");
    cmd->add_flag("-q,--quiet", o->quiet, "no progress bar (there is none when stderr is not a terminal)");
    cmd->callback([o] {
        auto tex = MotionTexture::open(o->file);
        nlohmann::json runs = nlohmann::json::array();
        ProgressBar bar(!o->quiet, ProgressBar::kTerminalOnly);
        for (const std::string& s : o->seeds) {
            const std::string stage = "seed " + s;
            runs.push_back(
                to_json(analyze_playback(tex, parse_seed(s, "--seed"), o->frames,
                                         [&](uint64_t d, uint64_t t) { bar.update(stage, double(d), double(t)); })));
            bar.update(stage, 1, 1);
        }
        bar.finish();
        nlohmann::json out = {{"texture", tex->name()}, {"version", tex->version()}, {"runs", runs}};
        if (o->loop) out["loop"] = to_json(analyze_loop(*tex, o->frames));
        if (o->json) {
            std::printf("%s\n", out.dump(2).c_str());
            return;
        }
        std::printf("source: %s; reversals count every vertex moving > 1e-4 of the diagonal\n",
                    runs.empty() || !runs[0]["source_loop"].get<bool>() ? "one-shot" : "loop");
        std::printf(
            "| seed | frames | accel ratio | reversals (source) | coverage | speed ratio | synthesized | KS accel | KS "
            "speed | worst stretch | fixed period | transitions | finite |\n");
        std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        auto row = [](const nlohmann::json& r, const std::string& seed) {
            std::printf(
                "| %s | %llu | %.3f | %.3f (%.3f) | %.1f%% | %.3f | %.1f%% | %.3f | %.3f | %.2f | %s | %llu | %s |\n",
                seed.c_str(), (unsigned long long)r["frames"].get<uint64_t>(), r["accel"]["ratio"].get<double>(),
                r["flips"]["output"].get<double>(), r["flips"]["source"].get<double>(),
                100 * r["coverage"].get<double>(), r["speed"]["ratio"].get<double>(),
                100 * r["synthesized_share"].get<double>(), r["ks"]["accel"].get<double>(),
                r["ks"]["speed"].get<double>(), r.value("worst_stretch", 0.0),
                r["fixed_period"].get<uint64_t>() ? std::to_string(r["fixed_period"].get<uint64_t>()).c_str() : "none",
                (unsigned long long)r["transitions"].get<uint64_t>(), r["finite"].get<bool>() ? "yes" : "NO");
        };
        for (const auto& r : runs) row(r, std::to_string(r["seed"].get<uint64_t>()));
        if (o->loop) row(out["loop"], "loop");
    });
}

}   // namespace motex::cli
