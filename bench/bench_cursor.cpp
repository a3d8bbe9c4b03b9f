// bench_cursor: the cost of signing a cursor (encode_cursor: fields + HMAC-SHA256 + base64url),
// which a frames body pays once a second of frames and once for its head, against OpenSSL's
// one-shot HMAC() of the same 49 bytes with the same key in the same run (what encode_cursor did
// before it kept a keyed context per thread, core/runtime/cursor.cpp).
//
//   bench_cursor [--cursors 200000]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <string>

#include "bench/markdown_table.h"
#include "core/runtime/cursor.h"

using namespace motex;

int main(int argc, char** argv) {
    int count = 200000;
    for (int i = 1; i + 1 < argc; i += 2)
        if (std::strcmp(argv[i], "--cursors") == 0) count = std::max(1, std::atoi(argv[i + 1]));
    using clock_type = std::chrono::steady_clock;
    const auto us_each = [count](clock_type::time_point t0) {
        return std::chrono::duration<double, std::micro>(clock_type::now() - t0).count() / count;
    };
    const std::string key = default_cursor_key();
    Cursor c;
    c.texture = 0x0123456789abcdefull;
    c.seed = 42;
    size_t chars = 0;
    encode_cursor(c);   // the thread's context is made once
    auto t0 = clock_type::now();
    for (int i = 0; i < count; ++i) {
        c.index = uint64_t(i);
        chars += encode_cursor(c).size();
    }
    const double encode_us = us_each(t0);

    unsigned char body[49], out[EVP_MAX_MD_SIZE];
    std::memset(body, 0x5a, sizeof body);
    unsigned int len = 0, sum = 0;
    t0 = clock_type::now();
    for (int i = 0; i < count; ++i) {
        body[0] = uint8_t(i);
        HMAC(EVP_sha256(), key.data(), int(key.size()), body, sizeof body, out, &len);
        sum += out[0];
    }
    const double oneshot_us = us_each(t0);
    if (chars != size_t(count) * 87 || len != 32) {
        std::fprintf(stderr, "bench_cursor: unexpected sizes (%zu chars, %u MAC bytes)\n", chars, len);
        return 1;
    }
    std::printf("\n%d cursors, one thread (checksum %u)\n\n", count, sum);
    bench::print_table_head({"", "µs a cursor", "× one-shot HMAC()"}, "lrr");
    bench::print_table_row({"encode_cursor (fields, keyed EVP_MAC, base64url)", bench::cell("%.3f", encode_us),
                            bench::cell("%.2f", encode_us / oneshot_us)});
    bench::print_table_row({"one-shot HMAC() of 49 bytes (baseline)", bench::cell("%.3f", oneshot_us), "1.00"});
    return 0;
}
