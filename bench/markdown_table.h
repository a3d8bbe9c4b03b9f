// The Markdown tables the benchmarks print on stdout (BENCHMARKS.md quotes them as printed):
// a head with its alignment rule, then one row per measurement, each flushed as it is printed.
#pragma once
#include <cstdarg>
#include <cstdio>
#include <initializer_list>
#include <string>

namespace motex::bench {

// One cell, printf-formatted.
[[gnu::format(printf, 1, 2)]] inline std::string cell(const char* format, ...) {
    char buf[128];
    va_list args;
    va_start(args, format);
    std::vsnprintf(buf, sizeof buf, format, args);
    va_end(args);
    return buf;
}

// "| a | b | ... |\n"
inline void print_table_row(std::initializer_list<std::string> cells) {
    std::string line = "|";
    for (const std::string& c : cells) line += " " + c + " |";
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
}

// The head row, then the rule: `align` has one letter per column, 'l' (text) or 'r' (numbers).
inline void print_table_head(std::initializer_list<std::string> heads, const std::string& align) {
    std::string rule = "|";
    for (char a : align) rule += a == 'r' ? "---:|" : "---|";
    print_table_row(heads);
    std::printf("%s\n", rule.c_str());
    std::fflush(stdout);
}

}   // namespace motex::bench
