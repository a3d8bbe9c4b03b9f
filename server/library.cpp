#include "server/library.h"

#include <cerrno>
#include <csignal>
#include <unistd.h>

#include "core/offline/build.h"
#include "core/tools/demo.h"
#include "core/format/error.h"
#include "core/tools/plot.h"
#include "server/params.h"

namespace fs = std::filesystem;

namespace motex::server {

std::shared_ptr<const std::vector<uint8_t>> Entry::heatmap_png() const {
    std::lock_guard lock(heatmap_mutex_);
    if (!heatmap_) {
        heatmap_ = std::make_shared<const std::vector<uint8_t>>(
            plot_cost_matrix_png(texture->cost_matrix(), texture->frame_count(), texture->transitions()));
    }
    return heatmap_;
}

std::shared_ptr<const ExactBasis> Entry::exact_basis() const {
    std::lock_guard lock(exact_mutex_);   // one computation per version; later requests wait for it
    if (!exact_) exact_ = std::make_shared<const ExactBasis>(encode_exact_basis(*texture));
    return exact_;
}

Library::Library(fs::path dir, Logger log) : dir_(std::move(dir)), log_(std::move(log)) {}

static std::shared_ptr<Entry> make_entry(const std::string& id, std::shared_ptr<const MotionTexture> t) {
    auto e = std::make_shared<Entry>();
    e->id = id;
    e->texture = std::move(t);
    return e;
}

const char* to_string(ReloadTrigger t) {
    switch (t) {
        case ReloadTrigger::Start: return "start";
        case ReloadTrigger::Signal: return "signal";
        case ReloadTrigger::Api: return "api";
        case ReloadTrigger::Watch: return "watch";
        case ReloadTrigger::Poll: return "poll";
    }
    return "?";
}

Library::ReloadResult Library::reload(ReloadTrigger trigger) {
    std::lock_guard wlock(write_mutex_);
    reloads_[size_t(trigger)].fetch_add(1, std::memory_order_relaxed);
    ReloadResult r;
    std::map<std::string, fs::path> on_disk;
    std::error_code ec;
    for (auto it = fs::directory_iterator(dir_, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
        const fs::path& p = it->path();
        if (p.extension() != ".mtex") continue;
        std::error_code ec2;
        if (!it->is_regular_file(ec2)) continue;
        std::string id = p.stem().string();
        if (!valid_id(id)) {
            log_("library: skipping " + p.string() + ": not a valid texture id");
            continue;
        }
        on_disk[id] = p;
    }
    if (ec) log_("library: cannot list " + dir_.string() + ": " + ec.message());

    for (auto& [id, path] : on_disk) {
        const auto stamp = stamp_of(path);
        {
            std::lock_guard lock(mutex_);
            auto m = stamps_.find(id);
            if (map_.count(id) && m != stamps_.end() && stamp && same_file(m->second, *stamp)) {
                ++r.unchanged;
                continue;
            }
        }
        try {
            auto tex = MotionTexture::open(path.string());
            std::lock_guard lock(mutex_);
            auto old = map_.find(id);
            if (old != map_.end() && old->second->texture->version() == tex->version()) {
                ++r.unchanged;
            } else {
                install(id, make_entry(id, std::move(tex)));
                ++r.loaded;
            }
            if (stamp) stamps_[id] = *stamp;
        } catch (const std::exception& e) {
            ++r.failed;
            log_(std::string("library: skipping ") + path.string() + ": " + e.what());
        }
    }
    std::lock_guard lock(mutex_);
    if (!ec) {   // never drop everything because listing failed
        for (auto it = map_.begin(); it != map_.end();) {
            if (!on_disk.count(it->first)) {
                mark_removed(it->first, *it->second);
                stamps_.erase(it->first);
                it = map_.erase(it);
                ++r.removed;
            } else {
                ++it;
            }
        }
    }
    return r;
}

std::shared_ptr<Entry> Library::get(const std::string& id) const {
    std::lock_guard lock(mutex_);
    auto it = map_.find(id);
    return it == map_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<Entry>> Library::list() const {
    std::lock_guard lock(mutex_);
    std::vector<std::shared_ptr<Entry>> out;
    for (auto& [id, e] : map_) out.push_back(e);
    return out;
}

size_t Library::size() const {
    std::lock_guard lock(mutex_);
    return map_.size();
}

void Library::install(const std::string& id, std::shared_ptr<Entry> e) {
    auto it = map_.find(id);
    if (it != map_.end()) {
        auto& old = replaced_[id];
        std::erase_if(old, [](const std::weak_ptr<Entry>& w) { return w.expired(); });
        old.push_back(it->second);
        it->second = std::move(e);
    } else {
        map_[id] = std::move(e);
    }
}

void Library::mark_removed(const std::string& id, Entry& current) {
    current.removed = true;
    auto it = replaced_.find(id);
    if (it == replaced_.end()) return;
    for (auto& w : it->second)
        if (auto e = w.lock()) e->removed = true;
    replaced_.erase(it);
}

std::shared_ptr<Entry> Library::put(const std::string& id, std::vector<uint8_t> bytes, bool* replaced) {
    // Validate first: nothing on disk changes for a bad upload.
    auto tex = MotionTexture::from_bytes(std::move(bytes), id + ".mtex");
    std::lock_guard wlock(write_mutex_);
    fs::path path = path_of(id);
    write_file_atomic(path.string(), tex->bytes());
    std::shared_ptr<const MotionTexture> mapped;
    try {
        mapped = MotionTexture::open(path.string());   // serve from the mmap, free the upload buffer
    } catch (const std::exception& e) {
        log_(std::string("library: reopening ") + path.string() + " failed, serving from memory: " + e.what());
        mapped = tex;
    }
    auto entry = make_entry(id, std::move(mapped));
    const auto stamp = stamp_of(path);
    std::lock_guard lock(mutex_);
    if (replaced) *replaced = map_.count(id) > 0;
    install(id, entry);
    if (stamp) stamps_[id] = *stamp;
    return entry;
}

bool Library::remove(const std::string& id) {
    std::lock_guard wlock(write_mutex_);
    std::shared_ptr<Entry> e;
    {
        std::lock_guard lock(mutex_);
        auto it = map_.find(id);
        if (it == map_.end()) return false;
        e = it->second;
        mark_removed(id, *e);
        map_.erase(it);
        stamps_.erase(id);
    }
    std::error_code ec;
    fs::remove(path_of(id), ec);
    if (ec) log_("library: removing " + path_of(id).string() + ": " + ec.message());
    return true;
}

void ensure_demo_textures(const fs::path& dir, const Logger& log) {
    fs::create_directories(dir);
    for (const char* name : {"flag", "tree"}) {
        fs::path p = dir / (std::string(name) + ".mtex");
        if (fs::exists(p)) continue;
        log(std::string("demo: building ") + p.string());
        MeshSequence seq = make_demo(name);
        BuildParams params;
        MtexContents contents = build_texture(seq, params);
        write_file_atomic(p.string(), serialize_mtex(contents));
    }
}

}   // namespace motex::server

namespace motex::server {

std::string upload_dir_prefix() { return "motexd-upload-" + std::to_string(::getpid()) + "-"; }

size_t remove_stale_files(const fs::path& dir, const Logger& log) {
    size_t removed = 0;
    std::error_code ec;
    for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.find(".mtex.tmp-") == std::string::npos || !it->is_regular_file()) continue;
        std::error_code rm;
        if (fs::remove(it->path(), rm)) {
            log("library: removed stale " + it->path().string());
            ++removed;
        }
    }
    // motexd-upload-<pid>-<hex>: only folders of processes that are gone (other motexd may share
    // the temp directory).
    const fs::path tmp = fs::temp_directory_path(ec);
    if (ec) return removed;
    const std::string prefix = "motexd-upload-";
    for (auto it = fs::directory_iterator(tmp, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.rfind(prefix, 0) != 0) continue;
        const std::string rest = name.substr(prefix.size());
        const size_t dash = rest.find('-');
        if (dash == std::string::npos || dash == 0) continue;
        pid_t pid = 0;
        try {
            pid = pid_t(std::stol(rest.substr(0, dash)));
        } catch (...) {
            continue;
        }
        if (pid <= 0 || ::kill(pid, 0) == 0 || errno != ESRCH) continue;   // alive (or not ours to judge)
        std::error_code rm;
        removed += size_t(fs::remove_all(it->path(), rm));
        if (!rm) log("removed the upload folder of a dead motexd: " + it->path().string());
    }
    return removed;
}

}   // namespace motex::server
