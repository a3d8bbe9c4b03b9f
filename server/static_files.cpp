#include "server/static_files.h"

#include <fstream>
#include <httplib.h>
#include <iterator>

#include "server/params.h"

namespace fs = std::filesystem;

namespace motex::server {

namespace {

const char* content_type(const fs::path& p) {
    const std::string ext = p.extension().string();
    if (ext == ".html" || ext == ".htm") return "text/html; charset=utf-8";
    if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
    if (ext == ".css") return "text/css; charset=utf-8";
    if (ext == ".json" || ext == ".map") return "application/json";
    if (ext == ".svg") return "image/svg+xml";
    if (ext == ".png") return "image/png";
    if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
    if (ext == ".ico") return "image/x-icon";
    if (ext == ".wasm") return "application/wasm";
    if (ext == ".glb") return "model/gltf-binary";
    if (ext == ".txt") return "text/plain; charset=utf-8";
    return "application/octet-stream";
}

// `inner` is inside `root` (both canonical), component by component.
bool inside(const fs::path& root, const fs::path& inner) {
    auto r = root.begin(), i = inner.begin();
    for (; r != root.end(); ++r, ++i)
        if (i == inner.end() || *r != *i) return false;
    return true;
}

}   // namespace

StaticFiles::StaticFiles(const fs::path& root) {
    std::error_code ec;
    root_ = fs::canonical(root, ec);
    if (ec) root_ = fs::absolute(root);
}

bool StaticFiles::serve(const std::string& path, httplib::Response& res) const {
    if (path.find('\0') != std::string::npos) throw bad_parameter("path", "the path contains a NUL byte");
    if (path.empty() || path[0] != '/') return false;
    fs::path rel = fs::path(path.substr(1)).lexically_normal();
    for (const auto& part : rel)
        if (part == "..") throw bad_parameter("path", "the path leaves the web root");
    fs::path target = root_ / rel;
    std::error_code ec;
    if (path.back() == '/' || fs::is_directory(target, ec)) target /= "index.html";
    const fs::path real = fs::canonical(target, ec);   // follows symlinks: the result must stay inside
    if (ec || !inside(root_, real) || !fs::is_regular_file(real, ec)) return false;
    std::ifstream f(real, std::ios::binary);
    if (!f) return false;
    std::string body((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    res.set_content(std::move(body), content_type(real));
    return true;
}

}   // namespace motex::server
