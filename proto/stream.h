// The motex stream format, version 1 (proto/STREAM.md): a header-only encoder and an
// incremental decoder shared by motexd, the motex CLI client and the tests.
//
// Encoding: every append_* function APPENDS to a caller-provided buffer (std::string or
// std::vector<uint8_t>/<char>), so a caller can reuse one buffer per stream and never allocate
// on the serving path once the buffer has grown. For zero-copy frame serving, write_frame_prefix
// fills a fixed 36-byte array (message header + FrameHeader) and the caller writes the Draco
// bytes straight from wherever they live.
//
// Decoding: StreamDecoder takes arbitrary byte pieces (1 byte, 4 KiB, a whole body) with feed()
// and yields complete messages with next(). It checks the preamble (magic, version) and rejects
// payloads over its limit with StreamError. Unknown message types are skipped by default
// (STREAM.md: clients must skip them); set skip_unknown(false) to see them.
#pragma once
#include <cstdint>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace motex::proto {

inline constexpr char kMagic[4] = {'M', 'T', 'X', 'S'};
inline constexpr uint16_t kVersion = 1;
inline constexpr size_t kPreambleSize = 8;
inline constexpr size_t kHeaderSize = 8;
inline constexpr size_t kFrameHeaderSize = 28;
inline constexpr size_t kFramePrefixSize = kHeaderSize + kFrameHeaderSize;   // 36
inline constexpr uint32_t kMaxPayload = 64u << 20;                           // 64 MiB
inline constexpr uint32_t kNone = 0xFFFFFFFFu;
inline constexpr const char* kContentType = "application/vnd.motex.stream";

enum class MsgType : uint16_t { Hello = 1, Frame = 2, Cursor = 3, End = 4, Error = 5 };

inline const char* to_string(MsgType t) {
    switch (t) {
        case MsgType::Hello: return "HELLO";
        case MsgType::Frame: return "FRAME";
        case MsgType::Cursor: return "CURSOR";
        case MsgType::End: return "END";
        case MsgType::Error: return "ERROR";
    }
    return "UNKNOWN";
}

// FRAME flags.
inline constexpr uint32_t kFlagTransitionStart = 1u << 0;
inline constexpr uint32_t kFlagSynthesized = 1u << 1;
inline constexpr uint32_t kFlagOnDemand = 1u << 2;
// Delta encoding (`encoding=delta`): the payload holds int32 grid coordinates (GRID_KEY) or
// their difference from the previous FRAME of this stream (GRID_DELTA); HELLO carries the grid.
inline constexpr uint32_t kFlagGridKey = 1u << 3;
inline constexpr uint32_t kFlagGridDelta = 1u << 4;
// Weights encoding (`encoding=weights`): the payload is the frame's terms, a weighted sum of at
// most 4 source frames of the basis (GET /v1/textures/{id}/basis), not positions
// (proto/weights.h).
inline constexpr uint32_t kFlagWeights = 1u << 5;

// Frame encodings a client can ask for (query parameter `encoding`).
inline constexpr const char* kEncodingDraco = "draco";       // absolute float positions (default)
inline constexpr const char* kEncodingDelta = "delta";       // key frame, then grid deltas
inline constexpr const char* kEncodingWeights = "weights";   // <= 4 (source frame, weight) terms

enum class FrameEncoding : uint8_t { Draco, Delta, Weights };
inline const char* to_string(FrameEncoding e) {
    switch (e) {
        case FrameEncoding::Draco: return kEncodingDraco;
        case FrameEncoding::Delta: return kEncodingDelta;
        case FrameEncoding::Weights: return kEncodingWeights;
    }
    return kEncodingDraco;
}
inline std::optional<FrameEncoding> parse_encoding(std::string_view s) {
    if (s == kEncodingDraco) return FrameEncoding::Draco;
    if (s == kEncodingDelta) return FrameEncoding::Delta;
    if (s == kEncodingWeights) return FrameEncoding::Weights;
    return std::nullopt;
}

// END reasons.
inline constexpr const char* kEndComplete = "complete";
inline constexpr const char* kEndShutdown = "shutdown";
inline constexpr const char* kEndTextureRemoved = "texture_removed";
inline constexpr const char* kEndSessionClosed = "session_closed";
inline constexpr const char* kEndLimit = "limit";

class StreamError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// ---- little-endian primitives -------------------------------------------------------------

namespace le {
inline void put16(uint8_t* p, uint16_t v) {
    p[0] = uint8_t(v);
    p[1] = uint8_t(v >> 8);
}
inline void put32(uint8_t* p, uint32_t v) {
    for (int i = 0; i < 4; ++i) p[i] = uint8_t(v >> (8 * i));
}
inline void put64(uint8_t* p, uint64_t v) {
    for (int i = 0; i < 8; ++i) p[i] = uint8_t(v >> (8 * i));
}
inline uint16_t get16(const uint8_t* p) { return uint16_t(p[0] | (p[1] << 8)); }
inline uint32_t get32(const uint8_t* p) {
    return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
inline uint64_t get64(const uint8_t* p) { return uint64_t(get32(p)) | (uint64_t(get32(p + 4)) << 32); }
}   // namespace le

// ---- FRAME header (28 bytes) --------------------------------------------------------------

struct FrameHeader {
    uint64_t index = 0;
    uint32_t source_frame = kNone;
    uint32_t flags = 0;
    uint32_t transition_from = kNone;
    uint32_t transition_landing = kNone;
    uint16_t step = 0;
    uint16_t steps = 0;

    bool transition_start() const { return flags & kFlagTransitionStart; }
    bool synthesized() const { return flags & kFlagSynthesized; }
    bool on_demand() const { return flags & kFlagOnDemand; }
    bool grid_key() const { return flags & kFlagGridKey; }
    bool grid_delta() const { return flags & kFlagGridDelta; }
    bool weights() const { return flags & kFlagWeights; }

    void write(uint8_t* out) const {   // exactly kFrameHeaderSize bytes
        le::put64(out + 0, index);
        le::put32(out + 8, source_frame);
        le::put32(out + 12, flags);
        le::put32(out + 16, transition_from);
        le::put32(out + 20, transition_landing);
        le::put16(out + 24, step);
        le::put16(out + 26, steps);
    }
    static FrameHeader read(const uint8_t* in) {
        FrameHeader h;
        h.index = le::get64(in + 0);
        h.source_frame = le::get32(in + 8);
        h.flags = le::get32(in + 12);
        h.transition_from = le::get32(in + 16);
        h.transition_landing = le::get32(in + 20);
        h.step = le::get16(in + 24);
        h.steps = le::get16(in + 26);
        return h;
    }
    bool operator==(const FrameHeader&) const = default;
};

// ---- encoding -----------------------------------------------------------------------------

template <class Buf>
concept ByteBuffer = requires(Buf b) {
    b.size();
    b.resize(size_t{});
    b.data();
}
&&sizeof(typename Buf::value_type) == 1;

namespace detail {
template <ByteBuffer Buf>
inline uint8_t* grow(Buf& buf, size_t n) {
    size_t old = buf.size();
    buf.resize(old + n);
    return reinterpret_cast<uint8_t*>(buf.data()) + old;
}
template <ByteBuffer Buf>
inline void append_bytes(Buf& buf, const void* data, size_t n) {
    if (n) std::memcpy(grow(buf, n), data, n);
}
}   // namespace detail

inline void write_preamble(uint8_t* out) {   // 8 bytes
    std::memcpy(out, kMagic, 4);
    le::put16(out + 4, kVersion);
    le::put16(out + 6, 0);
}

// `instance`: 0 in single streams; a multiplexed stream's instance (STREAM.md).
inline void write_header(uint8_t* out, MsgType type, uint32_t length, uint16_t instance = 0) {   // 8 bytes
    le::put32(out, length);
    le::put16(out + 4, uint16_t(type));
    le::put16(out + 6, instance);
}

// Sets the instance field of every whole message in [begin, end) (headers the append_* functions wrote).
inline void set_instance(uint8_t* begin, const uint8_t* end, uint16_t instance) {
    while (end - begin >= std::ptrdiff_t(kHeaderSize)) {
        le::put16(begin + 6, instance);
        begin += kHeaderSize + le::get32(begin);
    }
}

// Message header + FrameHeader for a frame whose Draco buffer has `draco_size` bytes. The
// caller sends these 36 bytes followed by the Draco bytes.
inline void write_frame_prefix(uint8_t* out, const FrameHeader& h, size_t draco_size) {
    write_header(out, MsgType::Frame, uint32_t(kFrameHeaderSize + draco_size));
    h.write(out + kHeaderSize);
}

template <ByteBuffer Buf>
inline void append_preamble(Buf& buf) {
    write_preamble(detail::grow(buf, kPreambleSize));
}

template <ByteBuffer Buf>
inline void append_header(Buf& buf, MsgType type, uint32_t length) {
    write_header(detail::grow(buf, kHeaderSize), type, length);
}

// Any message with an opaque payload (also usable for types this header does not know).
template <ByteBuffer Buf>
inline void append_message(Buf& buf, uint16_t type, std::span<const uint8_t> payload) {
    if (payload.size() > kMaxPayload) throw StreamError("motex stream: payload over 64 MiB");
    write_header(detail::grow(buf, kHeaderSize), MsgType(type), uint32_t(payload.size()));
    detail::append_bytes(buf, payload.data(), payload.size());
}

template <ByteBuffer Buf>
inline void append_json_message(Buf& buf, MsgType type, std::string_view json) {
    append_message(buf, uint16_t(type), {reinterpret_cast<const uint8_t*>(json.data()), json.size()});
}

// HELLO / END / ERROR carry UTF-8 JSON text (the caller serializes it).
template <ByteBuffer Buf>
inline void append_hello(Buf& buf, std::string_view json) {
    append_json_message(buf, MsgType::Hello, json);
}
template <ByteBuffer Buf>
inline void append_end(Buf& buf, std::string_view json) {
    append_json_message(buf, MsgType::End, json);
}
template <ByteBuffer Buf>
inline void append_error(Buf& buf, std::string_view json) {
    append_json_message(buf, MsgType::Error, json);
}

template <ByteBuffer Buf>
inline void append_frame(Buf& buf, const FrameHeader& h, std::span<const uint8_t> draco) {
    if (kFrameHeaderSize + draco.size() > kMaxPayload) throw StreamError("motex stream: frame over 64 MiB");
    write_frame_prefix(detail::grow(buf, kFramePrefixSize), h, draco.size());
    detail::append_bytes(buf, draco.data(), draco.size());
}

template <ByteBuffer Buf>
inline void append_cursor(Buf& buf, uint64_t next_index, std::string_view cursor) {
    uint8_t* p = detail::grow(buf, kHeaderSize + 8);
    write_header(p, MsgType::Cursor, uint32_t(8 + cursor.size()));
    le::put64(p + kHeaderSize, next_index);
    detail::append_bytes(buf, cursor.data(), cursor.size());
}

// Minimal JSON string escaping for callers that build small JSON payloads by hand.
inline std::string json_escape(std::string_view s) {
    std::string out;
    out.reserve(s.size() + 2);
    for (char c : s) {
        switch (c) {
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\n': out += "\\n"; break;
            case '\r': out += "\\r"; break;
            case '\t': out += "\\t"; break;
            default:
                if (uint8_t(c) < 0x20) {
                    char tmp[8];
                    std::snprintf(tmp, sizeof tmp, "\\u%04x", unsigned(uint8_t(c)));
                    out += tmp;
                } else {
                    out += c;
                }
        }
    }
    return out;
}

// END payload {"reason": ..., "cursor": ..., "next_index": ...}.
inline std::string end_json(std::string_view reason, std::string_view cursor, uint64_t next_index) {
    return "{\"reason\":\"" + json_escape(reason) + "\",\"cursor\":\"" + json_escape(cursor) +
        "\",\"next_index\":" + std::to_string(next_index) + "}";
}
// ERROR payload {"error": {"code": ..., "message": ...}}.
inline std::string error_json(std::string_view code, std::string_view message) {
    return "{\"error\":{\"code\":\"" + json_escape(code) + "\",\"message\":\"" + json_escape(message) + "\"}}";
}

// ---- decoding -----------------------------------------------------------------------------

struct Message {
    uint16_t type = 0;
    uint16_t instance = 0;   // multiplexed streams: the instance of a FRAME, CURSOR or END (header offset 6)
    std::vector<uint8_t> payload;

    MsgType msg_type() const { return MsgType(type); }
    bool is(MsgType t) const { return type == uint16_t(t); }
    std::string_view text() const {   // HELLO / END / ERROR JSON
        return {reinterpret_cast<const char*>(payload.data()), payload.size()};
    }
    // FRAME: throws StreamError if the payload is shorter than the 28-byte header.
    FrameHeader frame_header() const {
        if (!is(MsgType::Frame) || payload.size() < kFrameHeaderSize)
            throw StreamError("motex stream: FRAME payload shorter than 28 bytes");
        return FrameHeader::read(payload.data());
    }
    std::span<const uint8_t> draco() const {
        if (payload.size() < kFrameHeaderSize) throw StreamError("motex stream: FRAME payload shorter than 28 bytes");
        return std::span<const uint8_t>(payload).subspan(kFrameHeaderSize);
    }
    // CURSOR.
    uint64_t cursor_next_index() const {
        if (!is(MsgType::Cursor) || payload.size() < 8)
            throw StreamError("motex stream: CURSOR payload shorter than 8 bytes");
        return le::get64(payload.data());
    }
    std::string_view cursor_text() const {
        if (payload.size() < 8) throw StreamError("motex stream: CURSOR payload shorter than 8 bytes");
        return {reinterpret_cast<const char*>(payload.data()) + 8, payload.size() - 8};
    }
};

class StreamDecoder {
public:
    explicit StreamDecoder(uint32_t max_payload = kMaxPayload) : max_payload_(max_payload) {}

    // Appends a piece of the stream. Never throws; errors surface from next().
    void feed(const void* data, size_t n) {
        if (buf_.size() - pos_ + n > buf_.capacity() && pos_ > 0) compact();
        buf_.insert(buf_.end(), static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + n);
        total_ += n;
    }
    void feed(std::string_view s) { feed(s.data(), s.size()); }
    void feed(std::span<const uint8_t> s) { feed(s.data(), s.size()); }

    // The next complete message, or nullopt if more bytes are needed. Throws StreamError on a
    // bad preamble (magic, version) or a payload length over the limit; after an error the
    // decoder stays failed (every later call throws).
    std::optional<Message> next() {
        if (failed_) throw StreamError(error_);
        for (;;) {
            if (!preamble_) {
                if (avail() < kPreambleSize) {
                    // Reject a wrong magic as early as the bytes allow.
                    if (avail() > 0 && std::memcmp(cur(), kMagic, std::min<size_t>(avail(), 4)) != 0)
                        fail("motex stream: bad magic (not a motex stream)");
                    return std::nullopt;
                }
                if (std::memcmp(cur(), kMagic, 4) != 0) fail("motex stream: bad magic (not a motex stream)");
                version_ = le::get16(cur() + 4);
                if (version_ != kVersion)
                    fail("motex stream: unsupported stream format version " + std::to_string(version_));
                pos_ += kPreambleSize;
                preamble_ = true;
            }
            if (avail() < kHeaderSize) return std::nullopt;
            uint32_t length = le::get32(cur());
            uint16_t type = le::get16(cur() + 4);
            const uint16_t instance = le::get16(cur() + 6);
            if (length > max_payload_)
                fail("motex stream: message length " + std::to_string(length) + " over the limit of " +
                     std::to_string(max_payload_));
            if (avail() < kHeaderSize + length) return std::nullopt;
            const uint8_t* p = cur() + kHeaderSize;
            pos_ += kHeaderSize + length;
            ++messages_;
            if (skip_unknown_ && (type < 1 || type > 5)) {
                ++skipped_;
                continue;
            }
            Message m;
            m.type = type;
            m.instance = instance;
            m.payload.assign(p, p + length);
            if (type == uint16_t(MsgType::Frame) && length < kFrameHeaderSize)
                fail("motex stream: FRAME payload shorter than 28 bytes");
            if (type == uint16_t(MsgType::Cursor) && length < 8)
                fail("motex stream: CURSOR payload shorter than 8 bytes");
            return m;
        }
    }

    void skip_unknown(bool on) { skip_unknown_ = on; }
    bool preamble_seen() const { return preamble_; }
    uint16_t version() const { return version_; }
    size_t buffered() const { return buf_.size() - pos_; }   // bytes of an incomplete message
    uint64_t bytes_fed() const { return total_; }
    uint64_t messages() const { return messages_; }
    uint64_t skipped() const { return skipped_; }
    bool failed() const { return failed_; }

private:
    size_t avail() const { return buf_.size() - pos_; }
    const uint8_t* cur() const { return buf_.data() + pos_; }
    void compact() {
        buf_.erase(buf_.begin(), buf_.begin() + std::ptrdiff_t(pos_));
        pos_ = 0;
    }
    [[noreturn]] void fail(std::string msg) {
        failed_ = true;
        error_ = std::move(msg);
        throw StreamError(error_);
    }

    std::vector<uint8_t> buf_;
    size_t pos_ = 0;
    uint32_t max_payload_;
    bool preamble_ = false, failed_ = false, skip_unknown_ = true;
    uint16_t version_ = 0;
    uint64_t total_ = 0, messages_ = 0, skipped_ = 0;
    std::string error_;
};

// Decodes a whole stream held in memory (e.g. a frames?n=N body). Throws StreamError if it
// is malformed or ends inside a message.
inline std::vector<Message> decode_all(std::string_view bytes, uint32_t max_payload = kMaxPayload) {
    StreamDecoder d(max_payload);
    d.feed(bytes);
    std::vector<Message> out;
    while (auto m = d.next()) out.push_back(std::move(*m));
    if (d.buffered() != 0 || !d.preamble_seen()) throw StreamError("motex stream: truncated");
    return out;
}

}   // namespace motex::proto
