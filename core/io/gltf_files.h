// Which files a glTF may make us read. tinygltf's default file callbacks open any path a
// buffer's `uri` names (after expanding it with wordexp): an uploaded .glb naming
// "../../../../etc/passwd" had the daemon read it into vertex positions. These callbacks
// (the signatures of tinygltf::FsCallbacks) read only regular files inside one folder, after
// resolving "..", absolute paths and symlinks; data: URIs never reach them.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace motex {

struct FolderAccess {
    std::string root;      // canonical folder, "" when no external file may be read
    std::string refused;   // the first path refused, for the caller's error message
};

// The access for `folder` ("" : none). Throws InputError naming `file` if it cannot be resolved.
FolderAccess folder_access(const std::string& folder, const std::string& file);

// tinygltf::FsCallbacks, with `user` a FolderAccess*.
bool folder_file_exists(const std::string& path, void* user);
std::string folder_expand(const std::string& path, void* user);   // the path as is, never wordexp
bool folder_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user);
bool folder_write(std::string* err, const std::string& path, const std::vector<unsigned char>& data, void* user);

// A whole regular file (the glTF itself, which the caller names), as bytes.
std::vector<uint8_t> read_file_bytes(const std::string& path);

}   // namespace motex
