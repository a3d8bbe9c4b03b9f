// ResumingStream: a streamed GET that reconnects with the last cursor when the connection drops
// or the server ends the stream for shutdown/limit (cli/stream_client.h).
#include <algorithm>
#include <chrono>
#include <thread>

#include "cli/stream_client.h"

namespace motex::client {

// ---- resuming reader ----------------------------------------------------------------------

bool interruptible_sleep(double seconds, const std::function<bool()>& keep_going) {
    auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
        if (keep_going && !keep_going()) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return !keep_going || keep_going();
}

ResumingStream::ResumingStream(Url first, ResumeUrlFn resume, ResumeOptions options)
    : first_(std::move(first)), resume_(std::move(resume)), opt_(std::move(options)) {}

StreamOutcome ResumingStream::run(const StreamCallbacks& user) {
    StreamCallbacks cb = user;
    bool progressed = false;
    cb.on_hello = [&](const proto::Hello& h) {
        if (hello_ && h.version != hello_->version)
            throw proto::StreamError("motex stream: the texture version changed on reconnect (" + hello_->version +
                                     " -> " + h.version + "); frames cannot be continued");
        hello_ = h;
        if (user.on_hello) user.on_hello(h);
    };
    cb.on_frame = [&](const proto::FrameHeader& h, std::span<const uint8_t> d, size_t bytes) {
        if (last_index_ && h.index <= *last_index_) {
            ++duplicates_;
            return;
        }
        if (last_index_ && h.index > *last_index_ + 1) missing_ += h.index - *last_index_ - 1;
        last_index_ = h.index;
        progressed = true;
        if (user.on_frame) user.on_frame(h, d, bytes);
    };
    cb.on_cursor = [&](uint64_t next, std::string_view c) {
        cursor_.assign(c);
        cursor_next_ = next;
        if (user.on_cursor) user.on_cursor(next, c);
    };
    cb.keep_going = [&] {
        if (opt_.keep_going && !opt_.keep_going()) return false;
        return !user.keep_going || user.keep_going();
    };

    int attempt = 0;
    double backoff = opt_.first_backoff;
    std::string why;
    for (;;) {
        Url url = (attempt == 0 && reconnects_ == 0) ? first_ : resume_(cursor_, cursor_next_);
        progressed = false;
        StreamOutcome o;
        try {
            o = read_stream(url, cb, opt_.read_timeout);
        } catch (const HttpError& e) {
            if (reconnects_ == 0 && attempt == 0) throw;   // the first request: report it as is
            if (!e.retryable()) throw;
            o.how = StreamEnd::Dropped;
            o.detail = e.what();
        } catch (const ConnectError& e) {
            if (reconnects_ == 0 && attempt == 0) throw;
            o.how = StreamEnd::Dropped;
            o.detail = e.what();
        }
        if (o.how == StreamEnd::Stopped || o.how == StreamEnd::Error) return o;
        if (o.how == StreamEnd::End && o.end_reason != proto::kEndShutdown && o.end_reason != proto::kEndLimit)
            return o;
        // Dropped, or the server asked us to go elsewhere: reconnect with the cursor.
        why = o.how == StreamEnd::End ? "END " + o.end_reason : o.detail;
        if (o.how == StreamEnd::End && o.end.contains("cursor") && o.end["cursor"].is_string()) {
            cursor_ = o.end["cursor"].get<std::string>();
            cursor_next_ = o.end.value("next_index", cursor_next_);
        }
        if (progressed) {
            attempt = 0;
            backoff = opt_.first_backoff;
        }
        ++attempt;
        if (attempt > opt_.max_attempts)
            throw ConnectError("giving up after " + std::to_string(opt_.max_attempts) + " reconnect attempts: " + why);
        ++reconnects_;
        if (opt_.on_reconnect) opt_.on_reconnect(attempt, why);
        if (attempt > 1) {
            if (!interruptible_sleep(backoff, cb.keep_going)) {
                o.how = StreamEnd::Stopped;
                return o;
            }
            backoff = std::min(opt_.max_backoff, backoff * 2);
        }
        if (!cb.keep_going()) {
            o.how = StreamEnd::Stopped;
            return o;
        }
    }
}

}   // namespace motex::client
