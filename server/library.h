// The texture library: a thread-safe map id -> texture, backed by DIR/<id>.mtex files.
//
// Each id maps to an Entry holding one texture version. Replacing an id installs a new Entry;
// streams that hold the old Entry keep streaming the old version until they end. Removing an id
// marks its Entry `removed`: live streams on it end with END reason "texture_removed" at their
// next frame; frames?n=N responses finish their copy.
#pragma once
#include <array>
#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/runtime/motion_texture.h"
#include "core/offline/mtex_file.h"
#include "server/basis_body.h"
#include "server/file_stamp.h"

namespace motex::server {

struct Entry {
    std::string id;
    std::shared_ptr<const MotionTexture> texture;
    std::atomic<bool> removed{false};

    // heatmap.png of this version, computed on first request.
    std::shared_ptr<const std::vector<uint8_t>> heatmap_png() const;
    // The lossless basis of this version (GET .../basis?precision=exact), computed on first
    // request and kept while the entry lives (about the size of the texture's positions).
    std::shared_ptr<const ExactBasis> exact_basis() const;

private:
    mutable std::mutex exact_mutex_;
    mutable std::shared_ptr<const ExactBasis> exact_;
    mutable std::mutex heatmap_mutex_;
    mutable std::shared_ptr<const std::vector<uint8_t>> heatmap_;
};

using Logger = std::function<void(const std::string&)>;

// What asked for a rescan (motexd_library_reloads_total{trigger}): start-up, SIGHUP, POST
// /v1/library/reload, the inotify watcher, the polling watcher (server/library_watch.h).
enum class ReloadTrigger { Start, Signal, Api, Watch, Poll };
inline constexpr size_t kReloadTriggers = 5;
const char* to_string(ReloadTrigger t);

class Library {
public:
    Library(std::filesystem::path dir, Logger log);

    struct ReloadResult {
        size_t loaded = 0, unchanged = 0, removed = 0, failed = 0;
    };
    // Rescans DIR: new and changed files are (re)loaded, ids whose file is gone are removed,
    // unreadable files are logged and skipped (an id whose file turned bad keeps its old entry).
    // A file is "changed" when its FileStamp (size, mtime, inode; the header while recent) is.
    ReloadResult reload(ReloadTrigger trigger = ReloadTrigger::Api);
    uint64_t reloads(ReloadTrigger t) const { return reloads_[size_t(t)].load(std::memory_order_relaxed); }

    std::shared_ptr<Entry> get(const std::string& id) const;
    std::vector<std::shared_ptr<Entry>> list() const;   // sorted by id
    size_t size() const;

    // Validates `bytes` as a .mtex (throws InputError before touching disk), writes DIR/<id>.mtex
    // atomically and swaps the entry. Returns the new entry; `replaced` (if given) tells whether
    // the id existed, decided under the write lock (of two concurrent PUTs, one creates).
    std::shared_ptr<Entry> put(const std::string& id, std::vector<uint8_t> bytes, bool* replaced = nullptr);
    // Removes DIR/<id>.mtex and the entry, marking every version of the id still streamed
    // (also those replaced before) removed. False if there was no such id.
    bool remove(const std::string& id);

    const std::filesystem::path& dir() const { return dir_; }
    std::filesystem::path path_of(const std::string& id) const { return dir_ / (id + ".mtex"); }

private:
    std::filesystem::path dir_;
    Logger log_;
    mutable std::mutex mutex_;   // guards map_
    std::mutex write_mutex_;     // serializes writers (put, remove, reload)
    std::map<std::string, std::shared_ptr<Entry>> map_;
    std::map<std::string, FileStamp> stamps_;   // of the file each entry was loaded from
    std::array<std::atomic<uint64_t>, kReloadTriggers> reloads_{};
    // Versions replaced by a newer one that may still be streamed: removing the id ends them too.
    std::map<std::string, std::vector<std::weak_ptr<Entry>>> replaced_;
    void install(const std::string& id, std::shared_ptr<Entry> e);   // mutex_ held
    void mark_removed(const std::string& id, Entry& current);        // mutex_ held
};

// Start-up cleanup of what a killed motexd leaves: DIR/<id>.mtex.tmp-* (a PUT cut by kill -9)
// and upload folders of dead motexd processes in the temp directory. Returns files removed.
size_t remove_stale_files(const std::filesystem::path& library_dir, const Logger& log);
// The upload folder name prefix of this process (motexd-upload-<pid>-).
std::string upload_dir_prefix();

// Builds flag.mtex and tree.mtex into `dir` if missing (the quick-start library).
void ensure_demo_textures(const std::filesystem::path& dir, const Logger& log);

}   // namespace motex::server
