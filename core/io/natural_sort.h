// Natural ordering of file names: digit runs compare as numbers, so "2.obj" < "10.obj"
// and zero-padded names ("0001.obj") sort as their values.
#pragma once
#include <string>
#include <string_view>
#include <vector>

namespace motex {

// Strict weak order. Equal numbers with different padding ("01" vs "1") fall back to
// plain byte order so the result is still total and deterministic.
bool natural_less(std::string_view a, std::string_view b);
void natural_sort(std::vector<std::string>& names);

}   // namespace motex
