#include "server/library_watch.h"

#include <linux/magic.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/inotify.h>
#include <sys/vfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <chrono>
#include <cstring>
#include <map>
#include <optional>

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace motex::server {

namespace {

// Filesystems where another host's writes raise no inotify event on this one.
std::string network_fs_name(long type) {
    switch (static_cast<unsigned long>(type)) {
        case NFS_SUPER_MAGIC: return "nfs";
        case SMB_SUPER_MAGIC: return "smb";
        case 0xFF534D42UL: return "cifs";
        case 0xFE534D42UL: return "smb2";
        case 0x65735546UL: return "fuse";
        case 0x00C36400UL: return "ceph";
        case V9FS_MAGIC: return "9p";
        case AFS_SUPER_MAGIC: return "afs";
        case CODA_SUPER_MAGIC: return "coda";
        case 0x47504653UL: return "gpfs";
        case 0x0BD00BD0UL: return "lustre";
        default: return {};
    }
}

// The .mtex files of a rescan; not the temp files of atomic writes (ID.mtex.tmp-*), nor
// dot files (.jobs/ holds the job states).
bool is_texture_name(std::string_view name) {
    return name.size() > 5 && name.front() != '.' && name.substr(name.size() - 5) == ".mtex";
}

using Snapshot = std::map<std::string, FileStamp>;

Snapshot scan(const fs::path& dir) {
    Snapshot out;
    std::error_code ec;
    for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
        std::string name = it->path().filename().string();
        if (!is_texture_name(name)) continue;
        if (auto s = stamp_of(it->path())) out.emplace(std::move(name), *s);
    }
    return out;
}

bool same(const Snapshot& a, const Snapshot& b) {
    if (a.size() != b.size()) return false;
    for (auto ia = a.begin(), ib = b.begin(); ia != a.end(); ++ia, ++ib)
        if (ia->first != ib->first || !same_file(ia->second, ib->second)) return false;
    return true;
}

std::string secs(double s) {
    char b[32];
    std::snprintf(b, sizeof b, "%g s", s);
    return b;
}

Clock::duration seconds(double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

}   // namespace

std::string network_filesystem(const std::string& dir) {
    struct statfs st {};
    if (::statfs(dir.c_str(), &st) != 0) return {};
    return network_fs_name(long(st.f_type));
}

LibraryWatch::LibraryWatch(Library& library, WatchOptions o, Logger log)
    : library_(library), log_(std::move(log)), debounce_(o.debounce) {
    const std::string dir = library_.dir().string();
    stop_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    if (stop_fd_ < 0) throw std::runtime_error(std::string("library watch: eventfd: ") + std::strerror(errno));
    std::string why_poll;
    if (o.inotify) {
        inotify_fd_ = ::inotify_init1(IN_CLOEXEC | IN_NONBLOCK);
        const uint32_t mask = IN_CLOSE_WRITE | IN_MOVED_TO | IN_MOVED_FROM | IN_DELETE | IN_ATTRIB | IN_DELETE_SELF |
            IN_MOVE_SELF | IN_ONLYDIR;
        if (inotify_fd_ < 0 || ::inotify_add_watch(inotify_fd_, dir.c_str(), mask) < 0) {
            why_poll = std::string("inotify unavailable (") + std::strerror(errno) + ")";
            if (inotify_fd_ >= 0) ::close(inotify_fd_);
            inotify_fd_ = -1;
        }
    } else {
        why_poll = "--library-watch off";
    }
    const std::string netfs = network_filesystem(dir);
    if (o.poll > 0) {
        poll_ = o.poll;
    } else if (o.poll == 0 && (!why_poll.empty() || !netfs.empty())) {
        poll_ = kAutoPollSeconds;
        if (why_poll.empty()) why_poll = "network filesystem (" + netfs + "): inotify misses other hosts' writes";
    }
    log_("library watch on " + dir + ": " + (inotify_active() ? "inotify" : "no inotify") +
         (poll_ > 0 ? ", polling every " + secs(poll_) : ", no polling") +
         (why_poll.empty() ? "" : " (" + why_poll + ")"));
    if (!netfs.empty() && poll_ <= 0)
        log_("library watch: " + dir + " is on " + netfs + " and polling is off: other hosts' writes are not seen");
    thread_ = std::thread([this] { run(); });
}

LibraryWatch::~LibraryWatch() {
    stop();
    if (inotify_fd_ >= 0) ::close(inotify_fd_);
    if (stop_fd_ >= 0) ::close(stop_fd_);
}

void LibraryWatch::stop() {
    if (!thread_.joinable()) return;
    const uint64_t one = 1;
    (void)!::write(stop_fd_, &one, sizeof one);
    thread_.join();
}

bool LibraryWatch::read_events() {
    alignas(inotify_event) char buf[16 * 1024];
    bool relevant = false;
    for (;;) {
        const ssize_t n = ::read(inotify_fd_, buf, sizeof buf);
        if (n <= 0) return relevant;   // EAGAIN: drained
        for (ssize_t off = 0; off < n;) {
            const auto* ev = reinterpret_cast<const inotify_event*>(buf + off);
            off += ssize_t(sizeof(inotify_event) + ev->len);
            if (ev->mask & IN_Q_OVERFLOW) relevant = true;   // events were lost: rescan
            if (ev->mask & (IN_DELETE_SELF | IN_MOVE_SELF | IN_IGNORED)) {
                // The directory went away (or was moved): its watch is dead. Poll from now on,
                // so a directory put back at the same path is served again.
                if (!dir_gone_) log_("library watch: " + library_.dir().string() + " was removed or moved; polling");
                dir_gone_ = true;
                relevant = true;
            }
            if (ev->len > 0 && is_texture_name(ev->name)) relevant = true;
        }
    }
}

void LibraryWatch::run() {
    // One reload at once (see the constructor's comment in the header): the first event, or
    // without inotify the first poll.
    bool pending = inotify_active();
    Clock::time_point due = Clock::now();
    double poll = poll_;   // this thread's copy: a removed directory turns polling on
    Snapshot last;
    bool have_last = false;
    Clock::time_point next_poll = Clock::now();
    auto reload = [&](ReloadTrigger t) {
        auto r = library_.reload(t);
        if (r.loaded || r.removed || r.failed)
            log_(std::string("library: ") + to_string(t) + ": " + std::to_string(r.loaded) + " loaded, " +
                 std::to_string(r.removed) + " removed, " + std::to_string(r.failed) + " failed");
    };
    for (;;) {
        const auto now = Clock::now();
        std::optional<Clock::time_point> wake;
        if (pending) wake = due;
        if (poll > 0 && (!wake || next_poll < *wake)) wake = next_poll;
        int timeout_ms = -1;
        if (wake) {
            auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(*wake - now).count();
            timeout_ms = int(std::clamp<int64_t>(ms + 1, 0, 60'000));
        }
        pollfd fds[2] = {{stop_fd_, POLLIN, 0}, {inotify_fd_, POLLIN, 0}};
        const int rc = ::poll(fds, inotify_fd_ >= 0 ? 2 : 1, timeout_ms);
        if (rc < 0 && errno != EINTR) {
            log_(std::string("library watch: poll: ") + std::strerror(errno));
            return;
        }
        if (fds[0].revents & POLLIN) return;
        if (inotify_fd_ >= 0 && (fds[1].revents & POLLIN) && read_events() && !pending) {
            pending = true;
            due = Clock::now() + seconds(debounce_);   // from the first event: a stream of events cannot delay it
        }
        if (dir_gone_ && poll <= 0) poll = kAutoPollSeconds;
        if (pending && Clock::now() >= due) {
            pending = false;
            reload(ReloadTrigger::Watch);
        }
        if (poll > 0 && Clock::now() >= next_poll) {
            Snapshot now_files = scan(library_.dir());
            if (!have_last || !same(now_files, last)) {
                reload(ReloadTrigger::Poll);
                last = std::move(now_files);
                have_last = true;
            }
            next_poll = Clock::now() + seconds(poll);
        }
    }
}

}   // namespace motex::server
