// api::Error and the mapping of the engine's exceptions to its codes.
#include <new>
#include <stdexcept>

#include "core/format/error.h"
#include "core/runtime/cursor.h"
#include "lib/guard.h"
#include "motex/version.h"

namespace motex::api {

Error::Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
Error::~Error() = default;

void rethrow_as_error() {
    try {
        throw;
    } catch (const Error&) {
        throw;
    } catch (const InputError& e) {
        throw Error(ErrorCode::BadFile, e.what());
    } catch (const CursorError& e) {
        throw Error(ErrorCode::BadCursor, std::string("bad cursor: ") + e.what());
    } catch (const UsageError& e) {
        throw Error(ErrorCode::BadArgument, e.what());
    } catch (const std::invalid_argument& e) {
        throw Error(ErrorCode::BadArgument, e.what());
    } catch (const std::out_of_range& e) {
        throw Error(ErrorCode::BadArgument, e.what());
    } catch (const std::bad_alloc&) {
        throw Error(ErrorCode::Internal, "out of memory");
    } catch (const std::exception& e) {
        throw Error(ErrorCode::Internal, e.what());
    } catch (...) {
        throw Error(ErrorCode::Internal, "unknown error");
    }
}

const char* library_version() { return MOTEX_VERSION_STRING; }

}   // namespace motex::api
