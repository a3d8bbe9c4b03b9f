// The stream decoder as `motex fetch` / `motex play` run it (cli/stream_client.cpp): the bytes
// arrive in pieces through proto::StreamDecoder; HELLO goes to FrameDecoder::hello, FRAME
// payloads are decoded (Draco or grid key/delta), CURSOR texts through decode_cursor, END /
// ERROR bodies through parse_error_body. The first input byte picks the piece size.
#include <nlohmann/json.hpp>

#include "cli/stream_client.h"
#include "core/runtime/cursor.h"
#include "proto/frame_decoder.h"
#include "proto/stream.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    const size_t piece = size_t(data[0]) * 16 + 1;
    ++data, --size;
    motex::proto::StreamDecoder dec(1u << 20);
    motex::proto::FrameDecoder frames;
    try {
        for (size_t at = 0; at < size; at += piece) {
            dec.feed(data + at, std::min(piece, size - at));
            while (auto m = dec.next()) {
                switch (m->msg_type()) {
                    case motex::proto::MsgType::Hello: frames.hello(nlohmann::json::parse(m->text())); break;
                    case motex::proto::MsgType::Frame: (void)frames.frame(m->frame_header(), m->draco()); break;
                    case motex::proto::MsgType::Cursor:
                        (void)m->cursor_next_index();
                        (void)motex::decode_cursor(m->cursor_text());
                        break;
                    case motex::proto::MsgType::End:
                    case motex::proto::MsgType::Error: (void)motex::client::parse_error_body(m->text()); break;
                    default: break;
                }
            }
        }
    } catch (const std::exception&) {
        // StreamError, CursorError, json::exception: all clear errors.
    }
    return 0;
}
