// What identifies a library file's content without reading it: size, mtime (ns), inode, and,
// while the mtime is recent, the 40-byte .mtex header (which holds the content hash).
//
// An atomic write (temp + rename) gives the file a new inode, so a replace is seen even within
// one timestamp tick. A rewrite in place (or a copy that keeps the mtime, on a filesystem that
// reuses inodes) can keep size, mtime and inode: for a file whose mtime is within kRecent of
// now, a later write in the same tick is possible, so its header is read as well (a 40-byte
// read; the header's XXH3-128 changes with any content). Older files are trusted by their stat.
#pragma once
#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>

namespace motex::server {

struct FileStamp {
    int64_t mtime_ns = 0;
    uint64_t size = 0;
    uint64_t inode = 0;
    bool has_head = false;   // recent file: head holds its first 40 bytes
    std::array<uint8_t, 40> head{};
};

// Same content as far as the stamps tell: size, mtime and inode equal, and the headers too
// when both stamps hold one (a stamp taken after the recent window has none: its stat decides).
bool same_file(const FileStamp& a, const FileStamp& b);

// How long after its last write a file's stat is not trusted alone (coarse timestamps on
// network filesystems: NFS servers may round to a second, or more).
inline constexpr std::chrono::seconds kStampRecent{3};

// The stamp of `path`, or nullopt if it cannot be stat'ed (gone, or not a regular file).
std::optional<FileStamp> stamp_of(const std::filesystem::path& path);

}   // namespace motex::server
