#include "cli/output_checks.h"

#include <filesystem>
#include <vector>

#include "core/format/error.h"
#include "core/io/output_kind.h"

namespace fs = std::filesystem;

namespace motex::cli {

namespace {
std::string missing_parent(const std::string& path) {
    const fs::path parent = fs::absolute(path).parent_path();
    std::error_code ec;
    if (fs::is_directory(parent, ec)) return {};
    return "folder " + parent.string() + " does not exist";
}
}   // namespace

CLI::Validator animation_output() {
    return CLI::Validator(
        [](std::string& path) -> std::string {
            try {
                if (animation_output_kind(path) == AnimationOutput::ObjFolder) return {};
            } catch (const UsageError& e) {
                return e.what();
            }
            return missing_parent(path);
        },
        "PATH", "animation output");
}

CLI::Validator file_output(std::initializer_list<const char*> extensions) {
    std::vector<std::string> exts(extensions.begin(), extensions.end());
    return CLI::Validator(
        [exts](std::string& path) -> std::string {
            const std::string ext = lower_extension(path);
            bool ok = false;
            std::string list;
            for (const std::string& e : exts) {
                ok = ok || e == ext;
                list += (list.empty() ? "" : ", ") + e;
            }
            if (!ok)
                return "cannot write " + path + ": unsupported output extension '" + ext + "' (supported: " + list +
                    ")";
            return missing_parent(path);
        },
        "PATH", "file output");
}

}   // namespace motex::cli
