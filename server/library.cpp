#include "server/library.h"

#include "core/build.h"
#include "core/demo.h"
#include "core/error.h"
#include "core/plot.h"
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

Library::Library(fs::path dir, Logger log) : dir_(std::move(dir)), log_(std::move(log)) {}

static std::shared_ptr<Entry> make_entry(const std::string& id, std::shared_ptr<const MotionTexture> t) {
    auto e = std::make_shared<Entry>();
    e->id = id;
    e->texture = std::move(t);
    return e;
}

Library::ReloadResult Library::reload() {
    std::lock_guard wlock(write_mutex_);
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
        std::error_code ec2;
        auto mtime = fs::last_write_time(path, ec2);
        {
            std::lock_guard lock(mutex_);
            auto m = mtimes_.find(id);
            if (map_.count(id) && m != mtimes_.end() && m->second == mtime && !ec2) {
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
                map_[id] = make_entry(id, std::move(tex));
                ++r.loaded;
            }
            mtimes_[id] = mtime;
        } catch (const std::exception& e) {
            ++r.failed;
            log_(std::string("library: skipping ") + path.string() + ": " + e.what());
        }
    }
    std::lock_guard lock(mutex_);
    if (!ec) {   // never drop everything because listing failed
        for (auto it = map_.begin(); it != map_.end();) {
            if (!on_disk.count(it->first)) {
                it->second->removed = true;
                mtimes_.erase(it->first);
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

std::shared_ptr<Entry> Library::put(const std::string& id, std::vector<uint8_t> bytes) {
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
    std::error_code ec;
    auto mtime = fs::last_write_time(path, ec);
    std::lock_guard lock(mutex_);
    map_[id] = entry;
    if (!ec) mtimes_[id] = mtime;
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
        map_.erase(it);
        mtimes_.erase(id);
    }
    e->removed = true;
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

}  // namespace motex::server
