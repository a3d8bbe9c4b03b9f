#include "server/sessions.h"

namespace motex::server {

Session::Session(std::shared_ptr<Entry> e, std::unique_ptr<Player> p, uint64_t sd, std::string c)
    : entry(std::move(e)), seed(sd), client(std::move(c)), player_(std::move(p)) {
    touch();
}

Cursor Session::cursor() const {
    std::lock_guard lock(mutex_);
    return player_->cursor();
}

std::pair<Cursor, Cursor> Session::advance(int64_t n) {
    std::lock_guard lock(mutex_);
    const Cursor start = player_->cursor();
    for (int64_t i = 0; i < n; ++i) player_->next();
    return {start, player_->cursor()};
}

const PlayedFrame& Session::next() {
    // The mutex orders it with request_transition and state reads.
    std::lock_guard lock(mutex_);
    return player_->next();
}

Cursor Session::start_stream(bool delta_frames, bool frame_data) {
    std::lock_guard lock(mutex_);
    player_->set_frame_data(frame_data);
    player_->set_delta_frames(delta_frames);
    return player_->cursor();
}

void Session::request_transition(uint32_t to) {
    std::lock_guard lock(mutex_);
    player_->request_transition(to);
}

SessionClaim::SessionClaim(std::shared_ptr<Session> s) : s_(std::move(s)) {
    bool expected = false;
    if (!s_->streaming.compare_exchange_strong(expected, true))
        throw SessionError(SessionError::Kind::Busy, "session '" + s_->id + "' is already being streamed");
}

SessionClaim::~SessionClaim() {
    s_->touch();
    s_->streaming = false;
}

Sessions::Sessions(size_t max_sessions, double idle_timeout_seconds, int retry_after, size_t max_per_client)
    : max_(max_sessions),
      max_per_client_(max_per_client),
      idle_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(idle_timeout_seconds))),
      retry_after_(retry_after),
      reaper_([this] { reaper(); }) {}

Sessions::~Sessions() {
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
    }
    cv_.notify_all();
    reaper_.join();
}

std::shared_ptr<Session> Sessions::create(std::shared_ptr<Entry> entry, std::shared_ptr<MorphCache> cache,
                                          uint64_t seed, const Cursor* cursor, const std::string& client) {
    auto client_limit = [&] {
        return SessionError(SessionError::Kind::ClientLimit,
                            "this client address holds " + std::to_string(max_per_client_) +
                                " sessions (--max-sessions-per-client): delete some or let them expire",
                            retry_after_);
    };
    {
        std::lock_guard lock(mutex_);   // checked before the player is built, again below
        if (max_per_client_ && per_client_[client] >= max_per_client_) throw client_limit();
    }
    auto player = cursor ? std::make_unique<Player>(entry->texture, std::move(cache), *cursor)
                         : std::make_unique<Player>(entry->texture, std::move(cache), seed);
    auto s = std::make_shared<Session>(entry, std::move(player), cursor ? cursor->seed : seed, client);
    std::lock_guard lock(mutex_);
    if (map_.size() >= max_)
        throw SessionError(SessionError::Kind::Full, "too many sessions (" + std::to_string(max_) + ")", retry_after_);
    if (max_per_client_ && per_client_[client] >= max_per_client_) throw client_limit();
    do {
        s->id = "s-" + random_hex(16);
    } while (map_.count(s->id));
    map_[s->id] = s;
    ++per_client_[client];
    return s;
}

std::shared_ptr<Session> Sessions::get(const std::string& id) {
    std::lock_guard lock(mutex_);
    auto it = map_.find(id);
    if (it == map_.end()) return nullptr;
    it->second->touch();
    return it->second;
}

bool Sessions::remove(const std::string& id) {
    std::shared_ptr<Session> s;
    {
        std::lock_guard lock(mutex_);
        auto it = map_.find(id);
        if (it == map_.end()) return false;
        s = it->second;
        forget(*s);
        map_.erase(it);
    }
    s->closed = true;
    return true;
}

size_t Sessions::size() const {
    std::lock_guard lock(mutex_);
    return map_.size();
}

size_t Sessions::sweep() {
    auto now = std::chrono::steady_clock::now().time_since_epoch().count();
    std::vector<std::shared_ptr<Session>> dropped;
    {
        std::lock_guard lock(mutex_);
        for (auto it = map_.begin(); it != map_.end();) {
            auto& s = it->second;
            if (!s->streaming && now - s->last_used.load() > idle_.count()) {
                dropped.push_back(s);
                forget(*s);
                it = map_.erase(it);
            } else {
                ++it;
            }
        }
    }
    for (auto& s : dropped) s->closed = true;
    return dropped.size();
}

void Sessions::forget(const Session& s) {
    auto it = per_client_.find(s.client);
    if (it != per_client_.end() && --it->second == 0) per_client_.erase(it);
}

void Sessions::reaper() {
    std::unique_lock lock(mutex_);
    while (!stop_) {
        auto period = std::min<std::chrono::steady_clock::duration>(std::chrono::seconds(1),
                                                                    idle_ / 4 + std::chrono::milliseconds(10));
        cv_.wait_for(lock, period, [this] { return stop_; });
        if (stop_) break;
        lock.unlock();
        sweep();
        lock.lock();
    }
}

}   // namespace motex::server
