// Errors the engine reports to its callers. Every rejection of bad input names
// where the problem is: a file and a line or byte offset.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

namespace motex {

// Bad input data (a source animation, a .mtex file, a cursor...).
// what() reads "FILE:LOCATION: MESSAGE", e.g. "frames/12.obj:line 40: expected 3 coordinates".
class InputError : public std::runtime_error {
public:
    InputError(std::string file, std::string location, const std::string& message)
        : std::runtime_error(format(file, location, message)),
          file_(std::move(file)),
          location_(std::move(location)),
          message_(message) {}

    const std::string& file() const { return file_; }
    const std::string& location() const { return location_; }   // "line 12", "offset 1024", "" if whole file
    const std::string& message() const { return message_; }

    static std::string at_line(uint64_t line) { return "line " + std::to_string(line); }
    static std::string at_offset(uint64_t offset) { return "offset " + std::to_string(offset); }

private:
    static std::string format(const std::string& f, const std::string& l, const std::string& m) {
        std::string s = f;
        if (!l.empty()) s += ":" + l;
        return s + ": " + m;
    }
    std::string file_, location_, message_;
};

// A caller asked for something the engine cannot do with valid data (bad parameter value).
class UsageError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

}   // namespace motex
