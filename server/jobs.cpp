#include "server/jobs.h"

#include <algorithm>

#include "server/sessions.h"

namespace motex::server {

const char* to_string(JobState s) {
    switch (s) {
        case JobState::Queued: return "queued";
        case JobState::Running: return "running";
        case JobState::Done: return "done";
        case JobState::Failed: return "failed";
    }
    return "?";
}

void Job::set_stage(std::string_view stage, double progress) {
    std::lock_guard lock(mutex_);
    stage_ = std::string(stage);
    progress_ = std::clamp(progress, progress_, 1.0);   // never goes backwards
}

void Job::set_state(JobState s, std::string error) {
    std::lock_guard lock(mutex_);
    state_ = s;
    if (s == JobState::Done) {
        progress_ = 1;
        stage_ = "done";
    }
    if (s == JobState::Failed) {
        stage_ = "failed";
        error_ = std::move(error);
    }
}

JobState Job::state() const {
    std::lock_guard lock(mutex_);
    return state_;
}

nlohmann::json Job::to_json() const {
    std::lock_guard lock(mutex_);
    nlohmann::json j = {
        {"id", id_}, {"texture", texture_}, {"state", to_string(state_)}, {"stage", stage_}, {"progress", progress_}};
    j["error"] = error_.empty() ? nlohmann::json(nullptr) : nlohmann::json(error_);
    return j;
}

JobQueue::JobQueue(size_t threads, std::function<void(const std::string&)> log) : log_(std::move(log)) {
    for (size_t i = 0; i < std::max<size_t>(1, threads); ++i) threads_.emplace_back([this] { worker(); });
}

JobQueue::~JobQueue() {
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
        for (auto& [job, work] : queue_) job->set_state(JobState::Failed, "server stopped");
        queue_.clear();
    }
    cv_.notify_all();
    for (auto& t : threads_) t.join();
}

std::shared_ptr<Job> JobQueue::submit(const std::string& texture, Work work) {
    auto job = std::make_shared<Job>("j-" + random_hex(12), texture);
    {
        std::lock_guard lock(mutex_);
        jobs_[job->id()] = job;
        order_.push_back(job->id());
        // Forget the oldest finished jobs beyond 1000.
        while (order_.size() > 1000) {
            auto it = jobs_.find(order_.front());
            if (it != jobs_.end()) {
                auto st = it->second->state();
                if (st == JobState::Queued || st == JobState::Running) break;
                jobs_.erase(it);
            }
            order_.pop_front();
        }
        queue_.emplace_back(job, std::move(work));
    }
    cv_.notify_one();
    return job;
}

std::shared_ptr<Job> JobQueue::get(const std::string& id) const {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    return it == jobs_.end() ? nullptr : it->second;
}

std::map<std::string, uint64_t> JobQueue::counts() const {
    std::lock_guard lock(mutex_);
    std::map<std::string, uint64_t> out;
    for (auto& [id, j] : jobs_) ++out[to_string(j->state())];
    return out;
}

void JobQueue::worker() {
    for (;;) {
        std::pair<std::shared_ptr<Job>, Work> item;
        {
            std::unique_lock lock(mutex_);
            cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
            if (stop_) return;
            item = std::move(queue_.front());
            queue_.pop_front();
        }
        auto& [job, work] = item;
        job->set_state(JobState::Running);
        try {
            work(*job);
            job->set_state(JobState::Done);
            log_("job " + job->id() + " (" + job->texture() + "): done");
        } catch (const std::exception& e) {
            job->set_state(JobState::Failed, e.what());
            log_("job " + job->id() + " (" + job->texture() + "): failed: " + e.what());
        } catch (...) {
            job->set_state(JobState::Failed, "unknown error");
        }
    }
}

}   // namespace motex::server
