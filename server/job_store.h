// Job states in the shared library, so any replica answers GET /v1/jobs/{id}: one file per job,
// DIR/.jobs/<id>.json, written atomically (temp .<id>.json.tmp-* + rename) by the replica that
// runs the job, on every state change, on progress at most 4 times a second, and as a heartbeat
// every kHeartbeat while the job is queued or running.
//
// Files are untrusted when read (another process, a full disk, an operator): bounded size,
// regular files only (no FIFO or device can block a reader), every field checked; a bad file is
// JobFileError, never a crash. A job whose heartbeat is older than kStale is reported failed
// with `stale: true`: its replica died (or lost the directory) mid-job.
//
// Pruning (at start and after each finished job): temp files over a minute old, finished jobs'
// files over kKeepFinished old, and the oldest files beyond kMaxFiles.
#pragma once
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace motex::server {

struct JobFileError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

inline constexpr std::chrono::seconds kHeartbeat{5};
inline constexpr std::chrono::seconds kStale{30};
inline constexpr std::chrono::hours kKeepFinished{24};
inline constexpr size_t kMaxFiles = 1000;
inline constexpr size_t kMaxJobFileBytes = 64 << 10;

// What every job id looks like (j- and 24 hex digits: 96 random bits from getrandom, so ids of
// different replicas never meet and cannot be guessed). Only such names are ever read.
bool valid_job_id(std::string_view id);

class JobStore {
public:
    // `dir` is the library's .jobs folder (created by the first write). An empty path: a store
    // that keeps nothing.
    JobStore(std::filesystem::path dir, std::function<void(const std::string&)> log);

    bool enabled() const { return !dir_.empty(); }
    // This process, as named in the files ("host/pid").
    const std::string& replica() const { return replica_; }

    // Writes `state` (a Job's JSON) with `replica` and `updated_at` added. Failures are logged,
    // not thrown: a job does not fail because its state could not be shared.
    void write(nlohmann::json state) const;
    // The job's state as GET /v1/jobs answers it; nullopt when there is no such file.
    // Throws JobFileError for a file that is not a job state.
    std::optional<nlohmann::json> read(const std::string& id) const;
    // Returns the files removed.
    size_t prune() const;

private:
    std::filesystem::path dir_;
    std::function<void(const std::string&)> log_;
    std::string replica_;
};

}   // namespace motex::server
