// The OBJ reader (core/io/obj_sequence.h: our line scanner for v/f lines, then tinyobjloader)
// on one file: InputError or a valid single-frame sequence.
#include "core/format/error.h"
#include "core/io/obj_sequence.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = motex::fuzz::write_file("in.obj", std::span<const uint8_t>(data, size));
    try {
        motex::MeshSequence s = motex::read_obj(path);
        motex::validate(s, path);   // what it returns is a valid sequence
    } catch (const motex::InputError&) {}
    return 0;
}
