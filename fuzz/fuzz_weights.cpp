// encoding=weights as `motex fetch --encoding weights` runs it (proto/STREAM.md "Frame encodings"):
// a basis stream (GET /v1/textures/{id}/basis) through proto::BasisReader, then a weights stream
// through a FrameDecoder holding that basis, whose FRAME payloads go through proto::parse_weights.
// Input: u8 piece size (x16 + 1), u32 LE length of the basis stream, the basis stream, the
// weights stream. Each stream is fed in pieces through its own proto::StreamDecoder.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>

#include "proto/frame_decoder.h"
#include "proto/hello.h"
#include "proto/stream.h"
#include "proto/weights.h"

namespace {

using namespace motex::proto;

// The harness's BasisReader limit: past it an input would only measure the allocator.
constexpr uint64_t kMaxBasisFloats = uint64_t(1) << 24;   // 64 MiB

template <class OnMessage>
void feed(const uint8_t* data, size_t size, size_t piece, OnMessage&& on) {
    StreamDecoder dec(1u << 20);
    try {
        for (size_t at = 0; at < size; at += piece) {
            dec.feed(data + at, std::min(piece, size - at));
            while (auto m = dec.next()) on(*m);
        }
    } catch (const StreamError&) {
        // The documented rejections (any other exception is a finding); the next stream still runs.
    } catch (const nlohmann::json::exception&) {}
}

}   // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 5) return 0;
    const size_t piece = size_t(data[0]) * 16 + 1;
    uint32_t basis_len;
    std::memcpy(&basis_len, data + 1, 4);
    data += 5, size -= 5;
    const size_t split = std::min<size_t>(basis_len, size);

    // The payload parser on its own, on the first bytes as they are. An accepted payload has 1..4 finite terms, and writing them back parses to the same terms.
    try {
        const motex::FrameTerms t = parse_weights({data, std::min<size_t>(size, kMaxWeightsPayload)});
        if (t.count < 1 || t.count > motex::FrameTerms::kMax) __builtin_trap();
        for (const motex::FrameTerm& w : t)
            if (!std::isfinite(w.weight)) __builtin_trap();
        uint8_t back[kMaxWeightsPayload];
        if (!(parse_weights({back, write_weights_payload(back, t)}) == t)) __builtin_trap();
    } catch (const StreamError&) {}

    BasisReader reader(kMaxBasisFloats);
    feed(data, split, piece, [&](const auto& m) {
        if (m.msg_type() == MsgType::Hello) {
            reader.hello(Hello::from_json(nlohmann::json::parse(m.text())));
        } else if (m.msg_type() == MsgType::Frame) {
            reader.frame(m.frame_header(), m.draco());
        }
    });

    FrameDecoder frames;
    if (reader.complete()) {
        auto b = std::make_shared<const Basis>(reader.take());
        if (b->positions.size() != size_t(b->frames) * b->vertices * 3) __builtin_trap();
        frames.set_basis(std::move(b));
    }
    feed(data + split, size - split, piece, [&](const auto& m) {
        if (m.msg_type() == MsgType::Hello) {
            frames.hello(nlohmann::json::parse(m.text()));
        } else if (m.msg_type() == MsgType::Frame) {
            const auto pos = frames.frame(m.frame_header(), m.draco());
            // A weights frame is vertices x 3 positions of the basis, from 1..4 terms.
            if (m.frame_header().weights()) {
                if (pos.size() != size_t(frames.basis()->vertices) * 3) __builtin_trap();
                if (frames.terms().count < 1 || frames.terms().count > motex::FrameTerms::kMax) __builtin_trap();
            }
        }
    });
    return 0;
}
