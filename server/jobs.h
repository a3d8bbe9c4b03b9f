// Build jobs: uploads of source animations (glb, tar of OBJ frames) are built into textures
// by a small worker pool. GET /v1/jobs/{id} reports state, stage and progress, from memory on
// the replica running the job and from the shared library's DIR/.jobs/<id>.json on the others
// (server/job_store.h): a reporter thread writes each job's state there, at once on a state
// change, within 250 ms of progress, and every kHeartbeat while it is queued or running (the
// build threads never wait on the disk).
#pragma once
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "server/job_store.h"

namespace motex::server {

enum class JobState { Queued, Running, Done, Failed };
const char* to_string(JobState s);

class Job {
public:
    Job(std::string id, std::string texture) : id_(std::move(id)), texture_(std::move(texture)) {}
    const std::string& id() const { return id_; }
    const std::string& texture() const { return texture_; }

    // Thread-safe (build progress callbacks come from worker threads). progress is 0..1 overall.
    void set_stage(std::string_view stage, double progress);
    void set_state(JobState s, std::string error = {});
    JobState state() const;
    nlohmann::json to_json() const;
    uint64_t changes() const { return changes_.load(std::memory_order_acquire); }   // bumped by every set_*

private:
    std::atomic<uint64_t> changes_{0};
    std::string id_, texture_;
    mutable std::mutex mutex_;
    JobState state_ = JobState::Queued;
    std::string stage_ = "queued", error_;
    double progress_ = 0;
};

class JobQueue {
public:
    using Work = std::function<void(Job&)>;   // throws to fail the job
    // `state_dir`: where job states are shared (the library's .jobs); empty: memory only.
    JobQueue(size_t threads, std::function<void(const std::string&)> log, std::filesystem::path state_dir = {});
    ~JobQueue();   // finishes the running jobs, drops the queued ones, writes their last states

    std::shared_ptr<Job> submit(const std::string& texture, Work work);
    std::shared_ptr<Job> get(const std::string& id) const;   // this replica's jobs
    // GET /v1/jobs/{id}: this replica's job, else the shared state file of another replica's;
    // nullopt: no such job. Throws JobFileError for a state file that is not one.
    std::optional<nlohmann::json> lookup(const std::string& id) const;
    std::map<std::string, uint64_t> counts() const;   // by state name

private:
    void worker();
    void reporter();   // writes job states to the store
    std::function<void(const std::string&)> log_;
    JobStore store_;
    mutable std::mutex mutex_;
    std::condition_variable cv_;
    bool stop_ = false;
    std::deque<std::pair<std::shared_ptr<Job>, Work>> queue_;
    std::map<std::string, std::shared_ptr<Job>> jobs_;
    std::deque<std::string> order_;   // for forgetting old finished jobs
    std::vector<std::thread> threads_;
    // The reporter's wake-up (a state change) and what it wrote: job id -> changes() written.
    std::condition_variable report_cv_;
    bool report_now_ = false, report_stop_ = false;
    std::thread reporter_;
};

}   // namespace motex::server
