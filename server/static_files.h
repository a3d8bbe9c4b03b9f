// The static viewer (--web-root), served by motexd instead of httplib's mount point, which
// opens the decoded path with c_str() (a "%00" truncates it) and follows symlinks out of the
// root. Here: any NUL or ".." segment is refused (400), the resolved file (symlinks followed)
// must stay inside the canonical root and be a regular file (else 404).
#pragma once
#include <filesystem>
#include <string>

#include "server/httplib_fwd.h"

namespace motex::server {

class StaticFiles {
public:
    explicit StaticFiles(const std::filesystem::path& root);
    // Answers GET `path` (decoded, as httplib gives it); false if there is no such file.
    // Throws ApiError 400 for a path that could never name a file of the root.
    bool serve(const std::string& path, httplib::Response& res) const;

private:
    std::filesystem::path root_;   // canonical
};

}   // namespace motex::server
