// motex info FILE.mtex [--json]
#include <cstdio>

#include "cli/commands.h"
#include "core/tools/analysis.h"
#include "core/runtime/motion_texture.h"

namespace motex::cli {

nlohmann::json describe(const MotionTexture& t) {
    nlohmann::json transitions = nlohmann::json::array();
    for (const Transition& x : t.transitions())
        transitions.push_back({{"from", x.from},
                               {"landing", x.landing},
                               {"steps", x.steps},
                               {"kind", to_string(x.kind)},
                               {"cost", x.cost},
                               {"weight", x.weight}});
    nlohmann::json surface = {{"uv0", !t.uv0().empty()}, {"material", nullptr}};
    if (!t.material().is_null()) {
        size_t image_bytes = 0;
        for (auto img : t.material_images()) image_bytes += img.size();
        surface["material"] = {{"name", t.material()["material"].value("name", "")},
                               {"textures", t.material()["textures"].size()},
                               {"images", t.material_images().size()},
                               {"image_bytes", image_bytes}};
    }
    // XFRM: the glTF node's world matrix the positions already have (null: local = world).
    nlohmann::json node_transform = nullptr;
    if (!t.node_transform().empty())
        node_transform = std::vector<double>(t.node_transform().begin(), t.node_transform().end());
    uint32_t playable = 0;
    for (uint32_t f = 0; f < t.frame_count(); ++f) playable += t.playable(f);
    return {{"name", t.name()},
            {"version", t.version()},
            {"frames", t.frame_count()},
            {"vertices", t.vertex_count()},
            {"faces", t.triangles().size() / 3},
            {"fps", t.fps()},
            {"bytes", t.size_bytes()},
            {"playable_frames", playable},
            {"surface", surface},
            {"node_transform", node_transform},
            {"transitions", transitions},
            {"metadata", t.metadata()}};
}

void add_info(CLI::App& app) {
    auto file = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    auto* cmd = app.add_subcommand("info", "Describe a .mtex file");
    cmd->add_option("FILE", *file, ".mtex file")->required();
    cmd->add_flag("--json", *json, "machine-readable output");
    cmd->callback([file, json] {
        auto t = MotionTexture::open(*file);
        nlohmann::json d = describe(*t);
        if (*json) {
            std::printf("%s\n", d.dump(2).c_str());
            return;
        }
        const auto& st = t->metadata().value("stats", nlohmann::json::object());
        std::printf("%s  version %s\n", t->name().c_str(), t->version().c_str());
        std::printf("  %u frames x %u vertices, %zu faces, %.3g fps, %.1f KiB\n", t->frame_count(), t->vertex_count(),
                    t->triangles().size() / 3, t->fps(), t->size_bytes() / 1024.0);
        const auto& sf = d["surface"];
        if (sf["material"].is_null())
            std::printf("  surface: %s, no material\n", sf["uv0"].get<bool>() ? "UVs (TEXCOORD_0)" : "no UVs");
        else
            std::printf("  surface: %s, material \"%s\" (%zu textures, %zu images, %.1f KiB)\n",
                        sf["uv0"].get<bool>() ? "UVs (TEXCOORD_0)" : "no UVs",
                        sf["material"]["name"].get<std::string>().c_str(), sf["material"]["textures"].get<size_t>(),
                        sf["material"]["images"].get<size_t>(), sf["material"]["image_bytes"].get<double>() / 1024);
        if (const auto m = t->node_transform(); m.empty()) {
            std::printf("  node transform: none (positions are the mesh's local space)\n");
        } else {   // rows of the column-major matrix
            std::printf("  node transform (world matrix, applied to the positions; exports write local space):\n");
            for (int r = 0; r < 3; ++r)
                std::printf("    %.9g %.9g %.9g %.9g\n", m[size_t(r)], m[size_t(4 + r)], m[size_t(8 + r)],
                            m[size_t(12 + r)]);
        }
        std::printf("  playable frames: %u of %u\n", d["playable_frames"].get<uint32_t>(), t->frame_count());
        std::printf(
            "  transitions: %zu at %d locations (%d cuts, %d splines, %d blends, %d braked, %d retraces, %d "
            "synthesized frames)\n",
            t->transitions().size(), st.value("locations", 0), st.value("cuts", 0), st.value("splines", 0),
            st.value("blends", 0), st.value("braked", 0), st.value("retraces", 0), st.value("synthesized_frames", 0));
        for (const Transition& x : t->transitions())
            std::printf("    %5u -> %-5u %-7s %3u steps  cost %.3g\n", x.from, x.landing, to_string(x.kind), x.steps,
                        x.cost);
        if (!way_back_summary(t->metadata()).empty()) std::printf("  %s\n", way_back_summary(t->metadata()).c_str());
        std::printf("  draco: %.2f bits/vertex/frame (%d-bit quantization)\n", st.value("bits_per_vertex", 0.0),
                    t->metadata().value("draco", nlohmann::json::object()).value("quantization_bits", 0));
        std::printf("  build: %.2f s (cost matrix %.2f s)\n", st.value("build_seconds", 0.0),
                    st.value("cost_matrix_seconds", 0.0));
    });
}

}   // namespace motex::cli
