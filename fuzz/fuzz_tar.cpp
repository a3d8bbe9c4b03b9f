// The upload tar reader (server/tar_reader.h): extracts into a temp folder, which must then
// hold only plain .obj files directly inside it (no path escaped the folder).
#include <filesystem>

#include "fuzz/fuzz_support.h"
#include "server/tar_reader.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const fs::path dir = motex::fuzz::temp_dir() / "tar";
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::span<const uint8_t> bytes(data, size);
    (void)motex::server::is_tar(bytes);
    try {
        for (const fs::path& p : motex::server::extract_obj_tar(bytes, dir)) {
            if (p.parent_path() != dir || !fs::is_regular_file(fs::symlink_status(p))) __builtin_trap();
        }
    } catch (const motex::server::TarError&) {}
    // Nothing else may appear anywhere but in the folder, flat.
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.path().parent_path() != dir || !e.is_regular_file() || e.is_symlink()) __builtin_trap();
    return 0;
}
