// The standard process_* metrics every Prometheus client library exports, read from /proc/self
// at scrape time (Linux; a value that cannot be read is left out, never made up).
#pragma once
#include <ostream>

namespace motex::server {

// process_cpu_seconds_total, process_resident_memory_bytes, process_virtual_memory_bytes,
// process_open_fds, process_max_fds, process_start_time_seconds.
void render_process_metrics(std::ostream& o);

// motexd_build_info{version,commit} 1: the CMake project version and the git commit at
// configure time ("unknown" outside a git checkout).
void render_build_info(std::ostream& o);

}   // namespace motex::server
