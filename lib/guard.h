// The boundary of the public API: no engine exception type crosses it. Each exported function
// runs its body through guarded(), which rethrows what the engine threw as an api::Error.
#pragma once
#include <utility>

#include "motex/error.h"

namespace motex::api {

// Called inside a catch block: rethrows the current exception as an Error with its code.
[[noreturn]] void rethrow_as_error();

template <class F>
decltype(auto) guarded(F&& body) {
    try {
        return std::forward<F>(body)();
    } catch (...) {
        rethrow_as_error();
    }
}

}   // namespace motex::api
