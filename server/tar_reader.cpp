#include "server/tar_reader.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <set>

namespace fs = std::filesystem;

namespace motex::server {

bool is_tar(std::span<const uint8_t> bytes) {
    return bytes.size() >= 512 && std::memcmp(bytes.data() + 257, "ustar", 5) == 0;
}

static std::string field(const uint8_t* p, size_t n) {
    size_t len = 0;
    while (len < n && p[len] != 0) ++len;
    return std::string(reinterpret_cast<const char*>(p), len);
}

static uint64_t octal(const uint8_t* p, size_t n, const char* what) {
    if (p[0] & 0x80) {   // GNU base-256
        uint64_t v = 0;
        for (size_t i = 1; i < n; ++i) {
            if (v >> 56) throw TarError(std::string("tar: ") + what + " too large");
            v = (v << 8) | p[i];
        }
        return v;
    }
    uint64_t v = 0;
    size_t i = 0;
    while (i < n && (p[i] == ' ' || p[i] == 0)) ++i;
    for (; i < n && p[i] >= '0' && p[i] <= '7'; ++i) {
        if (v >> 60) throw TarError(std::string("tar: ") + what + " too large");
        v = v * 8 + (p[i] - '0');
    }
    return v;
}

static bool ends_with_obj(const std::string& name) {
    if (name.size() < 4) return false;
    std::string ext = name.substr(name.size() - 4);
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext == ".obj";
}

static void check_path(const std::string& path, uint64_t offset) {
    auto where = " (member at offset " + std::to_string(offset) + ")";
    if (path.empty()) throw TarError("tar: empty member name" + where);
    if (path[0] == '/') throw TarError("tar: absolute path '" + path + "'" + where);
    if (path.find('\0') != std::string::npos || path.find('\\') != std::string::npos)
        throw TarError("tar: bad character in '" + path + "'" + where);
    size_t start = 0;
    while (start <= path.size()) {
        size_t end = path.find('/', start);
        if (end == std::string::npos) end = path.size();
        if (path.compare(start, end - start, "..") == 0) throw TarError("tar: '..' in path '" + path + "'" + where);
        start = end + 1;
    }
}

std::vector<fs::path> extract_obj_tar(std::span<const uint8_t> bytes, const fs::path& dir) {
    std::vector<fs::path> written;
    std::set<std::string> names;
    std::string long_name;
    try {
        size_t pos = 0;
        bool ended = false;
        while (pos + 512 <= bytes.size()) {
            const uint8_t* h = bytes.data() + pos;
            if (std::all_of(h, h + 512, [](uint8_t b) { return b == 0; })) {
                ended = true;
                break;
            }
            // Checksum: sum of header bytes with the checksum field as spaces.
            uint64_t want = octal(h + 148, 8, "checksum");
            uint64_t sum = 0;
            for (size_t i = 0; i < 512; ++i) sum += (i >= 148 && i < 156) ? uint8_t(' ') : h[i];
            if (sum != want) throw TarError("tar: bad header checksum at offset " + std::to_string(pos));
            uint64_t size = octal(h + 124, 12, "size");
            char type = char(h[156]);
            size_t data = pos + 512;
            if (size > bytes.size() - data) throw TarError("tar: truncated member at offset " + std::to_string(pos));
            size_t next = data + ((size + 511) / 512) * 512;
            std::string name;
            if (!long_name.empty()) {
                name = long_name;
                long_name.clear();
            } else {
                name = field(h, 100);
                if (std::memcmp(h + 257, "ustar", 5) == 0) {
                    std::string prefix = field(h + 345, 155);
                    if (!prefix.empty()) name = prefix + "/" + name;
                }
            }
            if (type == 'L') {   // GNU long name for the next member
                long_name = field(bytes.data() + data, size_t(size));
            } else if (type == 'x' || type == 'g' || type == '5') {
                // pax headers, directories: skipped
            } else if (type == '0' || type == '\0' || type == '7') {
                check_path(name, pos);
                std::string base = fs::path(name).filename().string();
                if (ends_with_obj(base)) {
                    if (!names.insert(base).second) throw TarError("tar: duplicate frame name '" + base + "'");
                    fs::path out = dir / base;
                    std::ofstream f(out, std::ios::binary | std::ios::trunc);
                    f.write(reinterpret_cast<const char*>(bytes.data() + data), std::streamsize(size));
                    if (!f) throw TarError("tar: cannot write " + out.string());
                    written.push_back(out);
                }
            } else {
                check_path(name, pos);
                throw TarError("tar: member '" + name + "' is not a regular file (type '" + std::string(1, type) +
                               "')");
            }
            pos = next;
        }
        if (!ended && pos < bytes.size()) throw TarError("tar: truncated archive");
        if (written.empty()) throw TarError("tar: no .obj frames in the archive");
    } catch (...) {
        std::error_code ec;
        for (auto& p : written) fs::remove(p, ec);
        throw;
    }
    std::sort(written.begin(), written.end());
    return written;
}

}   // namespace motex::server
