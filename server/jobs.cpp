#include "server/jobs.h"

#include <algorithm>
#include <chrono>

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
    changes_.fetch_add(1, std::memory_order_release);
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
    changes_.fetch_add(1, std::memory_order_release);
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

JobQueue::JobQueue(size_t threads, std::function<void(const std::string&)> log, std::filesystem::path state_dir)
    : log_(std::move(log)), store_(std::move(state_dir), log_) {
    if (store_.enabled()) {
        if (size_t n = store_.prune()) log_("jobs: pruned " + std::to_string(n) + " old job state files");
        reporter_ = std::thread([this] { reporter(); });
    }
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
    if (reporter_.joinable()) {
        {
            std::lock_guard lock(mutex_);
            report_stop_ = true;
        }
        report_cv_.notify_all();
        reporter_.join();   // after a last pass: the final states are on disk
    }
}

void JobQueue::reporter() {
    using Clock = std::chrono::steady_clock;
    struct Written {
        uint64_t changes = 0;
        Clock::time_point at;
    };
    std::map<std::string, Written> written;
    auto last_prune = Clock::now();
    for (bool last = false; !last;) {
        std::vector<std::shared_ptr<Job>> jobs;
        {
            std::unique_lock lock(mutex_);
            // Progress at most 4 times a second; a state change (report_now_) at once.
            report_cv_.wait_for(lock, std::chrono::milliseconds(250), [this] { return report_now_ || report_stop_; });
            report_now_ = false;
            last = report_stop_;
            for (auto& [id, job] : jobs_) jobs.push_back(job);
        }
        const auto now = Clock::now();
        bool finished = false;
        for (auto& job : jobs) {
            const uint64_t c = job->changes();
            auto& w = written[job->id()];
            const JobState st = job->state();
            const bool active = st == JobState::Queued || st == JobState::Running;
            if (w.changes == c && (!active || now - w.at < kHeartbeat)) continue;
            finished = finished || !active;
            store_.write(job->to_json());
            w = {c, now};
        }
        // Forget what the queue forgot.
        if (written.size() > jobs.size()) {
            std::map<std::string, Written> keep;
            for (auto& job : jobs) keep[job->id()] = written[job->id()];
            written.swap(keep);
        }
        if (finished && now - last_prune > std::chrono::minutes(1)) {
            store_.prune();
            last_prune = now;
        }
    }
}

std::optional<nlohmann::json> JobQueue::lookup(const std::string& id) const {
    if (auto job = get(id)) {
        auto j = job->to_json();
        j["replica"] = store_.replica();
        return j;
    }
    return store_.read(id);
}

std::shared_ptr<Job> JobQueue::submit(const std::string& texture, Work work) {
    auto job = std::make_shared<Job>("j-" + random_hex(12), texture);
    // Shared before the job URL is handed out (any replica answers it at once), and before the
    // job is queued, so this write never lands after the reporter's newer ones.
    store_.write(job->to_json());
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
        auto report = [this] {
            {
                std::lock_guard lock(mutex_);
                report_now_ = true;
            }
            report_cv_.notify_one();
        };
        job->set_state(JobState::Running);
        report();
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
        report();
    }
}

}   // namespace motex::server
