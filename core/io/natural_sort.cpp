#include "core/io/natural_sort.h"

#include <algorithm>

namespace motex {

namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// Compares the digit runs starting at a[i] and b[j] by value and advances past them.
// Returns <0, 0, >0.
int compare_numbers(std::string_view a, size_t& i, std::string_view b, size_t& j) {
    while (i < a.size() && a[i] == '0') ++i;
    while (j < b.size() && b[j] == '0') ++j;
    size_t si = i, sj = j;
    while (i < a.size() && is_digit(a[i])) ++i;
    while (j < b.size() && is_digit(b[j])) ++j;
    std::string_view na = a.substr(si, i - si), nb = b.substr(sj, j - sj);
    if (na.size() != nb.size()) return na.size() < nb.size() ? -1 : 1;   // no leading zeros left
    return na.compare(nb);
}

}   // namespace

bool natural_less(std::string_view a, std::string_view b) {
    size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
        if (is_digit(a[i]) && is_digit(b[j])) {
            if (int c = compare_numbers(a, i, b, j)) return c < 0;
        } else {
            if (a[i] != b[j]) return (unsigned char)a[i] < (unsigned char)b[j];
            ++i, ++j;
        }
    }
    if ((i < a.size()) != (j < b.size())) return j < b.size();   // the prefix sorts first
    return a < b;
}

void natural_sort(std::vector<std::string>& names) {
    std::sort(names.begin(), names.end(),
              [](const std::string& a, const std::string& b) { return natural_less(a, b); });
}

}   // namespace motex
