// Keeps the library in step with its directory when other processes write it (replicas over
// one shared library, an operator's cp or rm): a thread that rescans on change.
//
//  * inotify on DIR (IN_CLOSE_WRITE, IN_MOVED_TO, IN_MOVED_FROM, IN_DELETE, IN_ATTRIB) for names
//    ending in ".mtex": the temp files of atomic writes (ID.mtex.tmp-*), dot files and .jobs/
//    are ignored. Events within `debounce` of the first are coalesced into one reload.
//  * Polling: every `poll` seconds the *.mtex files are stat'ed (server/file_stamp.h: size,
//    mtime ns, inode, the header of recently written files) and a differing set reloads.
//    inotify sees only this host's writes on a network filesystem (NFS, CIFS, FUSE, Ceph...),
//    so there polling is what converges.
//
// A reload is Library::reload(): only new or changed files are opened; replaced versions keep
// their live streams, removed ids end theirs with END texture_removed.
#pragma once
#include <atomic>
#include <string>
#include <thread>

#include "server/library.h"

namespace motex::server {

struct WatchOptions {
    bool inotify = true;   // --library-watch on|off
    // --library-poll: seconds between polling rescans. 0: automatic, no polling while inotify
    // works on a local filesystem, else every kAutoPollSeconds. Negative: never poll.
    double poll = 0;
    double debounce = 0.05;   // seconds a burst of events is gathered before one reload
};
inline constexpr double kAutoPollSeconds = 1;

// The name of DIR's filesystem type when it is a network or userspace one whose changes by
// other hosts inotify does not report ("nfs", "cifs", "fuse"...), else empty.
std::string network_filesystem(const std::string& dir);

class LibraryWatch {
public:
    // Starts the thread; the first reload runs at once (a file written between the start-up
    // reload and the watch being set is not missed).
    LibraryWatch(Library& library, WatchOptions options, Logger log);
    ~LibraryWatch();   // stop()
    LibraryWatch(const LibraryWatch&) = delete;
    LibraryWatch& operator=(const LibraryWatch&) = delete;

    void stop();   // wakes and joins the thread; idempotent
    bool inotify_active() const { return inotify_fd_ >= 0; }
    double poll_seconds() const { return poll_; }   // 0: not polling

private:
    void run();
    bool read_events();   // true if a relevant event (or an overflow) arrived
    Library& library_;
    Logger log_;
    double debounce_;
    double poll_ = 0;         // as configured; the thread may poll later (dir_gone_)
    bool dir_gone_ = false;   // the watched directory was removed or moved (thread only)
    int inotify_fd_ = -1;
    int stop_fd_ = -1;   // eventfd: stop() writes it
    std::thread thread_;
};

}   // namespace motex::server
