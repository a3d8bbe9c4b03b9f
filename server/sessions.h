// Sessions: server-side players that clients advance in steps (frames?n=N), stream live, and
// steer (request_transition). Every session's synthesized frames come from the one shared
// MorphCache. Sessions expire after an idle timeout (a session being streamed is never idle).
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "core/player.h"
#include "server/library.h"
#include "server/secure_random.h"

namespace motex::server {

struct Session {
    std::string id;
    std::shared_ptr<Entry> entry;       // the texture version this session plays
    uint64_t seed = 0;
    std::string client;                 // remote address that created it (per-client limit)

    std::mutex mutex;                   // guards player
    std::unique_ptr<Player> player;

    std::atomic<bool> streaming{false}; // a live stream or frames response is using the player
    std::atomic<bool> closed{false};    // deleted or expired
    std::atomic<int64_t> last_used{0};  // steady_clock ticks

    void touch() { last_used = std::chrono::steady_clock::now().time_since_epoch().count(); }
};

// Claims a session's player for one response (409 if another has it).
class SessionClaim {
public:
    explicit SessionClaim(std::shared_ptr<Session> s);   // throws ApiError 409
    ~SessionClaim();
    SessionClaim(const SessionClaim&) = delete;
    SessionClaim& operator=(const SessionClaim&) = delete;
    Session& operator*() const { return *s_; }
    Session* operator->() const { return s_.get(); }

private:
    std::shared_ptr<Session> s_;
};

class Sessions {
public:
    // max_per_client: live sessions one client address may hold (0: no limit; over it 429), so
    // one client cannot fill max_sessions and lock every other one out.
    Sessions(size_t max_sessions, double idle_timeout_seconds, int retry_after, size_t max_per_client = 0);
    ~Sessions();

    // Throws ApiError 503 when full, 429 when `client` holds its limit; CursorError from Player
    // for a bad cursor. Ids are "s-" + 128 bits from getrandom (they act as capabilities).
    std::shared_ptr<Session> create(std::shared_ptr<Entry> entry, std::shared_ptr<MorphCache> cache, uint64_t seed,
                                    const Cursor* cursor = nullptr, const std::string& client = {});
    std::shared_ptr<Session> get(const std::string& id);   // null if unknown; touches it
    bool remove(const std::string& id);
    size_t size() const;
    size_t sweep();   // drops idle sessions; returns how many

private:
    void reaper();
    void forget(const Session& s);   // mutex_ held
    size_t max_;
    size_t max_per_client_;
    std::map<std::string, size_t> per_client_;
    std::chrono::steady_clock::duration idle_;
    int retry_after_;
    mutable std::mutex mutex_;
    std::map<std::string, std::shared_ptr<Session>> map_;
    std::condition_variable cv_;
    bool stop_ = false;
    std::thread reaper_;
};


}  // namespace motex::server
