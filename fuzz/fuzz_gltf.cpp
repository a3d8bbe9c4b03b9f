// glTF / GLB morph animations (core/io/gltf_morph.h), as an upload reaches the builder: a .glb
// when the input starts with the GLB magic, else a .gltf. The file sits alone in a temp
// folder, so a relative "uri" finds nothing next to it.
#include <cstring>

#include "core/format/error.h"
#include "core/io/gltf_morph.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
    const std::string path =
        motex::fuzz::write_file(glb ? "gltf/in.glb" : "gltf/in.gltf", std::span<const uint8_t>(data, size));
    try {
        motex::MeshSequence s = motex::read_gltf_morph(path, 30);
        motex::validate(s, path);
    } catch (const motex::InputError&) {}
    return 0;
}
