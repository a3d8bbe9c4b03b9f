// The basis of encoding=weights streams, fetched once per texture version (cli/stream_client.h:
// fetch_basis, ensure_basis): GET {origin}{HELLO basis.url}&precision=..., read with
// proto::BasisReader.
#include <memory>

#include "cli/stream_client.h"

namespace motex::client {

proto::Basis fetch_basis(const Url& any, const proto::BasisRef& ref, const std::string& precision) {
    if (ref.url.empty() || ref.url[0] != '/')
        throw proto::StreamError("motex stream: the basis url '" + ref.url + "' is not a path");
    Url u = parse_url(any.origin() + ref.url);
    u.set("precision", precision);
    proto::BasisReader reader;
    StreamCallbacks cb;
    cb.on_hello = [&](const proto::Hello& h) {
        if (h.version != ref.version)
            throw proto::StreamError("motex basis: version " + h.version + ", the stream named " + ref.version);
        reader.hello(h);
    };
    cb.on_frame = [&](const proto::FrameHeader& h, std::span<const uint8_t> payload, size_t) {
        reader.frame(h, payload);
    };
    StreamOutcome out = read_stream(u, cb, 60);
    if (out.how == StreamEnd::Error)
        throw proto::StreamError("motex basis: " + u.str() + " ended with an error (" + out.error_code +
                                 "): " + out.error_message);
    if (out.how != StreamEnd::End || out.end_reason != proto::kEndComplete)
        throw proto::StreamError("motex basis: " + u.str() + " did not end with END complete" +
                                 (out.detail.empty() ? std::string() : " (" + out.detail + ")"));
    proto::Basis b = reader.take();
    if (b.frames != ref.frames)
        throw proto::StreamError("motex basis: " + std::to_string(b.frames) + " frames, the stream named " +
                                 std::to_string(ref.frames));
    return b;
}

void ensure_basis(proto::FrameDecoder& dec, const proto::Hello& hello, const Url& any) {
    if (dec.needs_basis(hello)) dec.set_basis(std::make_shared<const proto::Basis>(fetch_basis(any, *hello.basis)));
}

}   // namespace motex::client
