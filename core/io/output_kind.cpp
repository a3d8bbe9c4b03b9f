#include "core/io/output_kind.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "core/format/error.h"

namespace fs = std::filesystem;

namespace motex {

std::string lower_extension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

AnimationOutput animation_output_kind(const std::string& path) {
    if (path.empty()) throw UsageError("the output path is empty");
    if (path.back() == '/') return AnimationOutput::ObjFolder;
    std::error_code ec;
    if (fs::is_directory(path, ec)) return AnimationOutput::ObjFolder;
    const std::string ext = lower_extension(path);
    if (ext.empty()) return AnimationOutput::ObjFolder;
    if (ext == ".pc2") return AnimationOutput::Pc2;
    if (ext == ".glb") return AnimationOutput::Glb;
    throw UsageError("cannot write " + path + ": unsupported output extension '" + ext +
                     "' (supported: .pc2, .glb, or a folder of OBJ frames: a path ending in '/' or without an "
                     "extension)");
}

}   // namespace motex
