#include "core/offline/atomic_file.h"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

namespace motex {

void write_file_atomic(const std::string& path, std::span<const uint8_t> bytes) {
    namespace fs = std::filesystem;
    const auto sys_error = [](const std::string& what) {
        return std::runtime_error(what + ": " + std::strerror(errno));
    };
    std::string tmp = path + ".tmp-XXXXXX";
    int fd = ::mkstemp(tmp.data());
    if (fd < 0) throw sys_error("cannot create a temporary file next to " + path);
    // Captures errno first: close and unlink may change it.
    const auto fail = [&](const std::string& what) {
        const std::runtime_error e = sys_error(what);
        if (fd >= 0) ::close(fd);
        ::unlink(tmp.c_str());
        throw e;
    };
    ::fchmod(fd, 0644);   // mkstemp makes 0600; a texture is not a secret
    size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) fail("cannot write " + tmp);
        done += size_t(n);
    }
    if (::fsync(fd) != 0) fail("cannot fsync " + tmp);
    const int rc = ::close(fd);
    fd = -1;
    if (rc != 0) fail("cannot close " + tmp);
    if (::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot rename " + tmp + " to " + path);
    // The rename is durable only once the directory entry is on disk.
    fs::path dir = fs::path(path).parent_path();
    if (dir.empty()) dir = ".";
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
    }
}

}   // namespace motex
