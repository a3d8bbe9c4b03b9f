// The one exception libmotex throws: every failure of the public API is a motex::api::Error
// whose code says whose fault it is and whose what() names the file or argument at fault.
#pragma once
#include <stdexcept>
#include <string>

#include "motex/export.h"

namespace motex::api {

enum class ErrorCode {
    BadFile,       // the .mtex cannot be read or is not a valid texture (what() names file and offset)
    BadCursor,     // not a cursor, made with another key, or for another texture version
    BadArgument,   // a value out of range (frame, buffer size, cursor key)
    Internal,      // anything else (out of memory, a limit of the morph cache)
};

class MOTEX_API Error : public std::runtime_error {
public:
    Error(ErrorCode code, const std::string& message);
    ~Error() override;   // defined in the library: its type info is the library's
    ErrorCode code() const noexcept { return code_; }

private:
    ErrorCode code_;
};

}   // namespace motex::api
