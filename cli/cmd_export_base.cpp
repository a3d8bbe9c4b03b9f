// motex export-base FILE.mtex -o base.obj [--frame F]: the mesh a synthesized PC2 applies to
// (core/io/base_mesh.h), for Blender's Mesh Cache modifier (README "Blender").
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "core/io/base_mesh.h"
#include "core/runtime/motion_texture.h"

namespace motex::cli {

void add_export_base(CLI::App& app) {
    struct Opts {
        std::string file, output;
        uint32_t frame = 0;
    };
    auto o = std::make_shared<Opts>();
    auto* cmd = app.add_subcommand("export-base", "Write the base mesh (OBJ) that synthesized PC2 files apply to");
    cmd->add_option("FILE", o->file, ".mtex file")->required();
    cmd->add_option("-o,--output", o->output, "base mesh, .obj")->required();
    cmd->add_option("--frame", o->frame, "source frame whose positions the mesh has")->capture_default_str();
    cmd->callback([o] {
        const auto tex = MotionTexture::open(o->file);
        write_base_obj(*tex, o->output, o->frame);
        std::fprintf(stderr, "motex: wrote %s: %u vertices, %zu faces (source frame %u; no UVs, the .mtex has none)\n",
                     o->output.c_str(), tex->vertex_count(), tex->triangles().size() / 3, o->frame);
    });
}

}   // namespace motex::cli
