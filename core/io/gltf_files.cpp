#include "core/io/gltf_files.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "core/format/error.h"

namespace motex {

FolderAccess folder_access(const std::string& folder, const std::string& file) {
    FolderAccess a;
    if (folder.empty()) return a;
    std::error_code ec;
    a.root = std::filesystem::canonical(folder, ec).string();
    if (ec) throw InputError(file, "", "cannot resolve its folder " + folder);
    return a;
}

namespace {

// tinygltf tries `root/uri`, then `./uri`: only the first is ever allowed, and it is refused
// (and remembered, for the message) when the uri is absolute or resolves out of the root.
bool inside_folder(FolderAccess& a, const std::string& path) {
    if (a.root.empty()) {
        if (a.refused.empty()) a.refused = path;
        return false;
    }
    const std::string prefix = a.root + "/";
    if (path.compare(0, prefix.size(), prefix) != 0) return false;   // the "./uri" candidate
    std::error_code ec;
    const std::string p = std::filesystem::weakly_canonical(std::filesystem::path(path), ec).string();
    const bool ok = path.size() > prefix.size() && path[prefix.size()] != '/' && !ec && p.size() > prefix.size() &&
        p.compare(0, prefix.size(), prefix) == 0;
    if (!ok && a.refused.empty()) a.refused = path;
    return ok;
}

}   // namespace

bool folder_file_exists(const std::string& path, void* user) {
    std::error_code ec;
    return inside_folder(*static_cast<FolderAccess*>(user), path) && std::filesystem::is_regular_file(path, ec);
}

std::string folder_expand(const std::string& path, void*) { return path; }

bool folder_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
    if (!inside_folder(*static_cast<FolderAccess*>(user), path)) {
        if (err) *err = "outside the glTF's folder";
        return false;
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        if (err) *err = "cannot open";
        return false;
    }
    out->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    return true;
}

bool folder_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err = "writing is disabled";
    return false;
}

std::vector<uint8_t> read_file_bytes(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "", "not a readable file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, "", std::string("cannot open: ") + std::strerror(errno));
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}   // namespace motex
