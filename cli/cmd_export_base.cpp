// motex export-base FILE.mtex -o base.obj|base.glb [--frame F] [--space local|world]: the mesh
// a synthesized PC2 applies to (core/io/base_mesh.h), for Blender's Mesh Cache modifier (README
// "Blender"). Local space (the default) is what `motex synth -o x.pc2` writes by default.
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "cli/output_checks.h"
#include "core/io/base_mesh.h"
#include "core/io/export_space.h"
#include "core/io/output_kind.h"
#include "core/runtime/motion_texture.h"

namespace motex::cli {

void add_export_base(CLI::App& app) {
    struct Opts {
        std::string file, output, space = "local";
        uint32_t frame = 0;
    };
    auto o = std::make_shared<Opts>();
    auto* cmd =
        app.add_subcommand("export-base", "Write the base mesh (OBJ or GLB) that synthesized PC2 files apply to");
    cmd->add_option("FILE", o->file, ".mtex file")->required();
    cmd->add_option("-o,--output", o->output,
                    "base mesh: .obj (v, vt when the texture has UVs, f) or .glb (UVs, material, the node matrix)")
        ->required()
        ->check(file_output({".obj", ".glb"}));
    cmd->add_option("--frame", o->frame, "source frame whose positions the mesh has")->capture_default_str();
    cmd->add_option("--space", o->space,
                    "local: the mesh's own space, a glTF source's node transform left to the object (as motex synth "
                    "writes PC2 by default); world: the texture's positions as they are")
        ->check(CLI::IsMember({"local", "world"}))
        ->capture_default_str();
    cmd->callback([o] {
        const auto tex = MotionTexture::open(o->file);
        const ExportSpace space = parse_export_space(o->space);
        write_base_mesh(*tex, o->output, o->frame, space);
        std::fprintf(stderr, "motex: wrote %s: %u vertices, %zu faces (source frame %u, %s space%s; %s)\n",
                     o->output.c_str(), tex->vertex_count(), tex->triangles().size() / 3, o->frame, to_string(space),
                     tex->node_transform().empty() ? ", the texture has no node transform" : "",
                     tex->uv0().empty() ? "no UVs, the .mtex has none" : "with UVs");
        // What Blender's Mesh Cache needs to line a synthesized PC2 up (README "Blender").
        std::fprintf(stderr,
                     "motex: a PC2 from motex synth (same --space) starts at frame 0, one sample per frame, at %g fps "
                     "(Mesh Cache: Frame Start 1%s)\n",
                     double(tex->fps()),
                     lower_extension(o->output) == ".obj" ? "" : ", Forward +Z, Up -Y for a glTF import");
    });
}

}   // namespace motex::cli
