// Cursor decode, then resume: the text goes through decode_cursor; a cursor that decodes is
// handed to a Player of a small texture (Player checks it against the texture) and played.
// Inputs starting with '!' are raw cursor fields (encoded with encode_cursor, so the checksum
// or MAC is right) with the texture id of the test texture: forged cursors get past decoding.
#include <cstring>
#include <string>

#include "core/offline/build.h"
#include "core/runtime/cursor.h"
#include "core/format/error.h"
#include "core/offline/mtex_file.h"
#include "core/runtime/player.h"
#include "fuzz/tiny_mesh.h"

namespace {

std::shared_ptr<const motex::MotionTexture> texture() {
    static auto tex = motex::MotionTexture::from_bytes(
        motex::serialize_mtex(motex::build_texture(motex::fuzz::tiny_sequence(24), motex::BuildParams{})), "tiny.mtex");
    return tex;
}

template <class T>
T take(const uint8_t*& p, const uint8_t* end) {
    T v{};
    const size_t n = std::min<size_t>(sizeof v, size_t(end - p));
    std::memcpy(&v, p, n);
    p += n;
    return v;
}

motex::Cursor forged(const uint8_t* p, const uint8_t* end) {
    motex::Cursor c;
    c.texture = texture()->version_id();
    c.seed = take<uint8_t>(p, end);
    c.index = take<uint16_t>(p, end);
    c.frame = take<uint32_t>(p, end);
    c.step = take<uint16_t>(p, end);
    c.flags = take<uint8_t>(p, end);
    c.run = take<uint16_t>(p, end);
    c.pending = take<uint32_t>(p, end);
    c.transition.from = take<uint32_t>(p, end);
    c.transition.landing = take<uint32_t>(p, end);
    c.transition.steps = take<uint16_t>(p, end);
    c.transition.kind = motex::TransitionKind(take<uint8_t>(p, end) % (uint8_t(motex::kLastTransitionKind) + 1));
    return c;
}

}   // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    motex::Cursor c;
    try {
        if (size > 0 && data[0] == '!') {
            c = motex::decode_cursor(motex::encode_cursor(forged(data + 1, data + size)));
        } else {
            const std::string text(reinterpret_cast<const char*>(data), size);
            c = motex::decode_cursor(text);
            // Decoding is canonical: the cursor encodes back to the same text.
            if (motex::encode_cursor(c) != text) __builtin_trap();
        }
    } catch (const motex::CursorError&) {
        return 0;
    }
    try {
        auto cache = std::make_shared<motex::MorphCache>(size_t(16) << 20);
        motex::Player player(texture(), cache, c);
        for (int i = 0; i < 8; ++i) (void)player.next();
    } catch (const motex::CursorError&) {
    } catch (const motex::UsageError&) {}
    return 0;
}
