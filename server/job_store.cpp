#include "server/job_store.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <vector>

#include "core/offline/mtex_file.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace motex::server {

namespace {

double unix_now() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

std::string this_replica() {
    char host[256] = {};
    if (::gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "unknown");
    return std::string(host) + "/" + std::to_string(::getpid());
}

bool string_field(const json& j, const char* name, size_t max_len) {
    auto it = j.find(name);
    return it != j.end() && it->is_string() && it->get_ref<const std::string&>().size() <= max_len;
}

// A job state as this version writes it, or the reason it is not one.
std::string problem(const json& j, const std::string& id) {
    if (!j.is_object()) return "not a JSON object";
    if (!string_field(j, "id", 64) || j["id"] != id) return "id is not " + id;
    if (!string_field(j, "texture", 128)) return "no texture";
    if (!string_field(j, "state", 16)) return "no state";
    const std::string st = j["state"];
    if (st != "queued" && st != "running" && st != "done" && st != "failed") return "unknown state";
    if (!string_field(j, "stage", 64)) return "no stage";
    auto p = j.find("progress");
    if (p == j.end() || !p->is_number() || !std::isfinite(p->get<double>()) || *p < 0 || *p > 1)
        return "progress not in [0, 1]";
    auto e = j.find("error");
    if (e == j.end() || !(e->is_null() || (e->is_string() && e->get_ref<const std::string&>().size() <= 4096)))
        return "bad error";
    auto u = j.find("updated_at");
    if (u == j.end() || !u->is_number() || !std::isfinite(u->get<double>())) return "no updated_at";
    if (!string_field(j, "replica", 300)) return "no replica";
    return {};
}

std::string read_bounded(const fs::path& p, bool& missing) {
    missing = false;
    // O_NONBLOCK: a FIFO planted under a job's name must not block the reader.
    int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
    if (fd < 0) {
        missing = errno == ENOENT;
        if (missing) return {};
        throw JobFileError(std::string("cannot open: ") + std::strerror(errno));
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || size_t(st.st_size) > kMaxJobFileBytes) {
        ::close(fd);
        throw JobFileError("not a regular file of at most " + std::to_string(kMaxJobFileBytes) + " bytes");
    }
    std::string out(kMaxJobFileBytes + 1, '\0');
    size_t got = 0;
    while (got < out.size()) {
        ssize_t n = ::read(fd, out.data() + got, out.size() - got);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        got += size_t(n);
    }
    ::close(fd);
    if (got > kMaxJobFileBytes) throw JobFileError("larger than " + std::to_string(kMaxJobFileBytes) + " bytes");
    out.resize(got);
    return out;
}

}   // namespace

bool valid_job_id(std::string_view id) {
    if (id.size() != 26 || id.substr(0, 2) != "j-") return false;
    return std::all_of(id.begin() + 2, id.end(),
                       [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

JobStore::JobStore(fs::path dir, std::function<void(const std::string&)> log)
    : dir_(std::move(dir)), log_(std::move(log)), replica_(this_replica()) {}

void JobStore::write(json state) const {
    if (!enabled() || !state.contains("id") || !state["id"].is_string()) return;
    const std::string id = state["id"];
    if (!valid_job_id(id)) return;
    if (state["error"].is_string() && state["error"].get_ref<const std::string&>().size() > 4000)
        state["error"] = state["error"].get<std::string>().substr(0, 4000);
    state["replica"] = replica_;
    state["updated_at"] = unix_now();
    const std::string text = state.dump();
    try {
        // Created with the first job, so a motexd that builds nothing leaves the library as it is.
        fs::create_directories(dir_);
        // write_file_atomic: temp file beside the target, fsync, rename.
        write_file_atomic((dir_ / (id + ".json")).string(), std::vector<uint8_t>(text.begin(), text.end()));
    } catch (const std::exception& e) {
        log_("jobs: cannot write the state of " + id + ": " + e.what());
    }
}

std::optional<json> JobStore::read(const std::string& id) const {
    if (!enabled() || !valid_job_id(id)) return std::nullopt;
    bool missing = false;
    const std::string text = read_bounded(dir_ / (id + ".json"), missing);
    if (missing) return std::nullopt;
    json j = json::parse(text, nullptr, false);
    if (j.is_discarded()) throw JobFileError("not JSON");
    if (auto p = problem(j, id); !p.empty()) throw JobFileError(p);
    const double age = unix_now() - j["updated_at"].get<double>();
    const std::string st = j["state"];
    if ((st == "queued" || st == "running") && age > double(kStale.count())) {
        j["error"] = "replica " + j["replica"].get<std::string>() + " stopped reporting this job " +
            std::to_string(int64_t(age)) + " s ago (it died or lost the library)";
        j["state"] = "failed";
        j["stage"] = "failed";
        j["stale"] = true;
    }
    return j;
}

size_t JobStore::prune() const {
    if (!enabled()) return 0;
    struct File {
        fs::path path;
        fs::file_time_type mtime;
    };
    std::vector<File> jobs;
    size_t removed = 0;
    const auto now = fs::file_time_type::clock::now();
    std::error_code ec;
    auto drop = [&](const fs::path& p) {
        std::error_code rm;
        if (fs::remove(p, rm)) ++removed;
    };
    for (auto it = fs::directory_iterator(dir_, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
        const std::string name = it->path().filename().string();
        std::error_code e2;
        if (!it->is_regular_file(e2)) continue;
        const auto mtime = it->last_write_time(e2);
        if (e2) continue;
        if (name.find(".json.tmp-") != std::string::npos) {
            if (now - mtime > std::chrono::minutes(1)) drop(it->path());   // a writer killed mid-write
            continue;
        }
        if (name.size() < 5 || name.substr(name.size() - 5) != ".json") continue;
        if (!valid_job_id(name.substr(0, name.size() - 5))) continue;
        // Any job this old is over: done, failed, or stale for a day.
        if (now - mtime > kKeepFinished)
            drop(it->path());
        else
            jobs.push_back({it->path(), mtime});
    }
    if (jobs.size() > kMaxFiles) {
        std::sort(jobs.begin(), jobs.end(), [](const File& a, const File& b) { return a.mtime < b.mtime; });
        for (size_t i = 0; i + kMaxFiles < jobs.size(); ++i) drop(jobs[i].path);
    }
    return removed;
}

}   // namespace motex::server
