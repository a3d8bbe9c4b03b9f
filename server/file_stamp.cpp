#include "server/file_stamp.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <ctime>

namespace motex::server {

bool same_file(const FileStamp& a, const FileStamp& b) {
    if (a.mtime_ns != b.mtime_ns || a.size != b.size || a.inode != b.inode) return false;
    return !a.has_head || !b.has_head || a.head == b.head;
}

std::optional<FileStamp> stamp_of(const std::filesystem::path& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return std::nullopt;
    FileStamp s;
    s.mtime_ns = int64_t(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
    s.size = uint64_t(st.st_size);
    s.inode = uint64_t(st.st_ino);
    timespec now{};
    ::clock_gettime(CLOCK_REALTIME, &now);
    const int64_t now_ns = int64_t(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
    const int64_t recent_ns = std::chrono::nanoseconds(kStampRecent).count();
    // A future mtime (clock skew between hosts of a network filesystem) is recent too.
    if (now_ns - s.mtime_ns < recent_ns) {
        int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd >= 0) {
            ssize_t n = ::pread(fd, s.head.data(), s.head.size(), 0);
            ::close(fd);
            s.has_head = n > 0;
        }
    }
    return s;
}

}   // namespace motex::server
