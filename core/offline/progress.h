// Progress reporting for long jobs (builds). Callbacks may be called from worker
// threads; implementations must be thread-safe. Return false to cancel.
#pragma once
#include <functional>
#include <string_view>

namespace motex {

// stage: short name ("cost matrix", "encode"), done/total: units of that stage.
using ProgressFn = std::function<bool(std::string_view stage, double done, double total)>;

class Cancelled : public std::exception {
public:
    const char* what() const noexcept override { return "cancelled"; }
};

}   // namespace motex
