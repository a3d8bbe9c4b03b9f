// Build jobs: uploads of source animations (glb, tar of OBJ frames) are built into textures
// by a small worker pool. GET /v1/jobs/{id} reports state, stage and progress.
#pragma once
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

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

private:
    std::string id_, texture_;
    mutable std::mutex mutex_;
    JobState state_ = JobState::Queued;
    std::string stage_ = "queued", error_;
    double progress_ = 0;
};

class JobQueue {
public:
    using Work = std::function<void(Job&)>;   // throws to fail the job
    JobQueue(size_t threads, std::function<void(const std::string&)> log);
    ~JobQueue();   // finishes the running jobs, drops the queued ones

    std::shared_ptr<Job> submit(const std::string& texture, Work work);
    std::shared_ptr<Job> get(const std::string& id) const;
    std::map<std::string, uint64_t> counts() const;   // by state name

private:
    void worker();
    std::function<void(const std::string&)> log_;
    mutable std::mutex mutex_;
    std::condition_variable cv_;
    bool stop_ = false;
    std::deque<std::pair<std::shared_ptr<Job>, Work>> queue_;
    std::map<std::string, std::shared_ptr<Job>> jobs_;
    std::deque<std::string> order_;   // for forgetting old finished jobs
    std::vector<std::thread> threads_;
};

}   // namespace motex::server
