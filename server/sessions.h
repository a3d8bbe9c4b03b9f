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
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "core/runtime/player.h"
#include "server/library.h"
#include "server/secure_random.h"

namespace motex::server {

// Why a session could not be created or claimed; the router maps it to an HTTP status
// (server/sessions_api.cpp), so this layer knows nothing of HTTP.
class SessionError : public std::runtime_error {
public:
    enum class Kind {
        Full,          // max_sessions reached
        ClientLimit,   // this client address holds max_per_client
        Busy,          // another response has the player
    };
    SessionError(Kind kind, const std::string& message, int retry_after = 0)
        : std::runtime_error(message), kind(kind), retry_after(retry_after) {}
    Kind kind;
    int retry_after;   // seconds, for Full and ClientLimit
};

// A session's player behind its own lock: every method locks inside.
class Session {
public:
    Session(std::shared_ptr<Entry> entry, std::unique_ptr<Player> player, uint64_t seed, std::string client);

    std::string id;                       // set once by Sessions::create, before it is shared
    const std::shared_ptr<Entry> entry;   // the texture version this session plays
    const uint64_t seed;
    const std::string client;   // remote address that created it (per-client limit)

    std::atomic<bool> streaming{false};   // a live stream or frames response is using the player
    std::atomic<bool> closed{false};      // deleted or expired
    std::atomic<int64_t> last_used{0};    // steady_clock ticks

    void touch() { last_used = std::chrono::steady_clock::now().time_since_epoch().count(); }

    Cursor cursor() const;
    // Plays n frames (nothing is copied); returns the cursors before and after them.
    std::pair<Cursor, Cursor> advance(int64_t n);
    // The next frame; it stays valid until the next call. Only the claim holder calls it.
    const PlayedFrame& next();
    // Sets the encoding for the frames that follow; returns the cursor they start at.
    // delta_frames: fill grid keys/deltas; frame_data false: terms only (encoding=weights).
    Cursor start_stream(bool delta_frames, bool frame_data = true);
    void request_transition(uint32_t to);   // UsageError from Player when `to` cannot be reached

private:
    mutable std::mutex mutex_;
    std::unique_ptr<Player> player_;
};

// Claims a session's player for one response (SessionError Busy if another has it).
class SessionClaim {
public:
    explicit SessionClaim(std::shared_ptr<Session> s);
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

    // Throws SessionError Full / ClientLimit; CursorError from Player for a bad cursor. Ids are "s-" + 128 bits from getrandom (they act as capabilities).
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

}   // namespace motex::server
