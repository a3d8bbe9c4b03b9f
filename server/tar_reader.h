// Safe extraction of an uploaded tar (ustar / GNU / pax) of OBJ frames.
#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace motex::server {

class TarError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// True if `bytes` look like a ustar archive ("ustar" at offset 257).
bool is_tar(std::span<const uint8_t> bytes);

// Writes every regular *.obj member into `dir` (flattened to its file name) and returns the
// written paths. Rejects (TarError, nothing kept) absolute paths, ".." components, links,
// devices, duplicate names, bad checksums and truncated archives. Directories and other file
// types (.mtl, pax headers) are skipped. Throws TarError if no .obj was found.
std::vector<std::filesystem::path> extract_obj_tar(std::span<const uint8_t> bytes, const std::filesystem::path& dir);

}   // namespace motex::server
