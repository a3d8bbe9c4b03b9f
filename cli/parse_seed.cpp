#include <charconv>

#include "cli/commands.h"

namespace motex::cli {

uint64_t parse_seed(const std::string& text, const std::string& option) {
    uint64_t v = 0;
    auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (text.empty() || ec != std::errc() || p != text.data() + text.size())
        throw CLI::ValidationError(option, "'" + text + "' is not a non-negative 64-bit integer");
    return v;
}

}   // namespace motex::cli
