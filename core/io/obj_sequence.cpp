#include "core/io/obj_sequence.h"

#include <algorithm>
#include <cctype>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>
#include <tiny_obj_loader.h>

#include "core/format/error.h"
#include "core/io/load_limits.h"
#include "core/io/natural_sort.h"

namespace fs = std::filesystem;

namespace motex {

namespace {

struct ObjFrame {
    std::vector<float> positions;
    std::vector<uint32_t> triangles;
};

std::string read_text_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, "", std::string("cannot open: ") + std::strerror(errno));
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Calls f(line_number, line) for every line starting with `keyword` followed by blanks.
void for_each_line(const std::string& text, std::string_view keyword,
                   const std::function<void(uint64_t, std::string_view)>& f) {
    uint64_t line_no = 0;
    for (size_t pos = 0; pos < text.size();) {
        size_t end = text.find('\n', pos);
        if (end == std::string::npos) end = text.size();
        std::string_view line(text.data() + pos, end - pos);
        ++line_no;
        pos = end + 1;
        size_t s = line.find_first_not_of(" \t");
        if (s == std::string_view::npos) continue;
        line.remove_prefix(s);
        if (line.size() > keyword.size() && line.substr(0, keyword.size()) == keyword &&
            (line[keyword.size()] == ' ' || line[keyword.size()] == '\t'))
            f(line_no, line.substr(keyword.size()));
    }
}

// Next blank-separated token of `s` (advancing it), or empty at the end.
std::string_view next_token(std::string_view& s) {
    size_t b = s.find_first_not_of(" \t\r");
    if (b == std::string_view::npos) return s = {}, std::string_view{};
    size_t e = s.find_first_of(" \t\r", b);
    if (e == std::string_view::npos) e = s.size();
    std::string_view t = s.substr(b, e - b);
    s.remove_prefix(e);
    return t;
}

// tinyobjloader reads "nan", "inf" and out-of-range numbers without complaint, and fills
// missing coordinates with 0: check every `v` line ourselves so the error names the line.
// Returns the number of `v` lines.
size_t check_vertex_lines(const std::string& text, const std::string& file) {
    size_t count = 0;
    for_each_line(text, "v", [&](uint64_t line_no, std::string_view rest) {
        ++count;
        for (int k = 0; k < 3; ++k) {
            std::string_view tok = next_token(rest);
            if (tok.empty()) throw InputError(file, InputError::at_line(line_no), "expected 3 coordinates");
            std::string_view digits = tok[0] == '+' ? tok.substr(1) : tok;
            double d = 0;
            auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), d);
            if (ec == std::errc::result_out_of_range || (ec == std::errc() && !std::isfinite(float(d))))
                throw InputError(file, InputError::at_line(line_no),
                                 "non-finite coordinate '" + std::string(tok) + "'");
            if (ec != std::errc() || end != digits.data() + digits.size())
                throw InputError(file, InputError::at_line(line_no), "bad number '" + std::string(tok) + "'");
            if (std::abs(d) > kMaxCoordinate)
                throw InputError(file, InputError::at_line(line_no),
                                 "coordinate '" + std::string(tok) + "' is beyond +-1e15");
        }
    });
    return count;
}

// tinyobjloader parses face indices with wrap-around ("f 1 2 99999999999999999999" becomes a
// valid face): parse each vertex index ourselves, exactly, before it does.
void check_face_lines(const std::string& text, const std::string& file, size_t vertex_count) {
    for_each_line(text, "f", [&](uint64_t line_no, std::string_view rest) {
        for (std::string_view tok = next_token(rest); !tok.empty(); tok = next_token(rest)) {
            const std::string_view index = tok.substr(0, tok.find('/'));   // v, v/vt, v//vn, v/vt/vn
            int64_t idx = 0;
            auto [end, ec] = std::from_chars(index.data(), index.data() + index.size(), idx);
            if (ec == std::errc::result_out_of_range ||
                (ec == std::errc() && end == index.data() + index.size() &&
                 (idx == 0 || (idx < 0 ? uint64_t(0) - uint64_t(idx) : uint64_t(idx)) > vertex_count)))
                throw InputError(file, InputError::at_line(line_no),
                                 "vertex index " + std::string(index) + " out of range (" +
                                     std::to_string(vertex_count) + " vertices)");
            if (ec != std::errc() || end != index.data() + index.size())
                throw InputError(file, InputError::at_line(line_no), "bad vertex index '" + std::string(tok) + "'");
        }
    });
}

// tinyobjloader only warns about face indices past the last vertex: find the line ourselves.
[[noreturn]] void throw_index_out_of_range(const std::string& text, const std::string& file, size_t vertex_count) {
    for_each_line(text, "f", [&](uint64_t line_no, std::string_view rest) {
        for (std::string_view tok = next_token(rest); !tok.empty(); tok = next_token(rest)) {
            long long idx = 0;
            std::from_chars(tok.data(), tok.data() + tok.size(), idx);
            if (idx > 0 && size_t(idx) > vertex_count)
                throw InputError(file, InputError::at_line(line_no),
                                 "vertex index " + std::to_string(idx) + " out of range (" +
                                     std::to_string(vertex_count) + " vertices)");
        }
    });
    throw InputError(file, "", "face vertex index out of range");
}

// "line N" from a tinyobjloader message, or "" when it names none.
std::string line_of(const std::string& message) {
    size_t p = message.find("line ");
    if (p == std::string::npos) return "";
    size_t b = p + 5, e = b;
    while (e < message.size() && message[e] >= '0' && message[e] <= '9') ++e;
    return e > b ? "line " + message.substr(b, e - b) : "";
}

std::string trimmed(std::string s) {
    while (!s.empty() && std::isspace((unsigned char)s.back())) s.pop_back();
    return s;
}

ObjFrame parse_obj_text(const std::string& text, const std::string& file) {
    check_face_lines(text, file, check_vertex_lines(text, file));

    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.vertex_color = false;
    tinyobj::ObjReader reader;
    if (!reader.ParseFromString(text, "", config)) {   // no .mtl: materials are irrelevant here
        std::string err = trimmed(reader.Error());
        throw InputError(file, line_of(err), err.empty() ? "cannot parse OBJ" : err);
    }

    ObjFrame frame;
    frame.positions.assign(reader.GetAttrib().vertices.begin(), reader.GetAttrib().vertices.end());
    const size_t vertex_count = frame.positions.size() / 3;
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        for (unsigned char n : shape.mesh.num_face_vertices)
            if (n != 3) throw InputError(file, "", "face with " + std::to_string(n) + " vertices after triangulation");
        for (const tinyobj::index_t& i : shape.mesh.indices) {
            if (i.vertex_index < 0 || size_t(i.vertex_index) >= vertex_count)
                throw_index_out_of_range(text, file, vertex_count);
            frame.triangles.push_back(uint32_t(i.vertex_index));
        }
    }
    return frame;
}

ObjFrame parse_obj(const std::string& file) { return parse_obj_text(read_text_file(file), file); }

// Same vertex count and faces as the first frame, or an InputError naming `file`.
void check_same_topology(const ObjFrame& frame, const ObjFrame& first, const std::string& file,
                         const std::string& first_file) {
    const std::string first_name = fs::path(first_file).filename().string();
    if (frame.positions.size() != first.positions.size())
        throw InputError(file, "",
                         "has " + std::to_string(frame.positions.size() / 3) + " vertices, first frame (" + first_name +
                             ") has " + std::to_string(first.positions.size() / 3));
    if (frame.triangles.size() != first.triangles.size())
        throw InputError(file, "",
                         "has " + std::to_string(frame.triangles.size() / 3) + " faces, first frame (" + first_name +
                             ") has " + std::to_string(first.triangles.size() / 3));
    auto diff = std::mismatch(frame.triangles.begin(), frame.triangles.end(), first.triangles.begin());
    if (diff.first != frame.triangles.end())
        throw InputError(file, "",
                         "face " + std::to_string((diff.first - frame.triangles.begin()) / 3) +
                             " differs from the first frame (" + first_name + ")");
}

// The folder's own name, also for "dir/" and ".".
std::string folder_name(const std::string& dir) {
    fs::path p = fs::absolute(dir).lexically_normal();
    if (p.filename().empty()) p = p.parent_path();
    return p.filename().string();
}

bool has_obj_extension(const fs::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    return ext == ".obj";
}

std::string frame_file_name(uint32_t f) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05u.obj", f + 1);
    return name;
}

}   // namespace

MeshSequence read_obj_sequence(const std::string& dir, float fps) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw InputError(dir, "", "not a folder");
    std::vector<std::string> names;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
        if (e.is_regular_file() && has_obj_extension(e.path())) names.push_back(e.path().filename().string());
    if (ec) throw InputError(dir, "", "cannot list folder: " + ec.message());
    if (names.empty()) throw InputError(dir, "", "no .obj files in folder");
    natural_sort(names);
    std::vector<std::string> files;
    for (const std::string& n : names) files.push_back((fs::path(dir) / n).string());

    const ObjFrame first = parse_obj(files[0]);
    MeshSequence seq;
    seq.name = folder_name(dir);
    seq.fps = fps;
    seq.vertex_count = uint32_t(first.positions.size() / 3);
    seq.frame_count = uint32_t(files.size());
    seq.triangles = first.triangles;
    seq.positions.resize(files.size() * first.positions.size());
    std::copy(first.positions.begin(), first.positions.end(), seq.positions.begin());

    // Frames are independent: parse them on all cores. Workers claim frames in order, so when
    // one fails every earlier frame is still parsed and the error reported is the first bad file.
    std::vector<std::exception_ptr> errors(files.size());
    std::atomic<size_t> next{1};
    std::atomic<bool> failed{false};
    auto worker = [&] {
        while (!failed) {
            const size_t i = next++;
            if (i >= files.size()) return;
            try {
                ObjFrame frame = parse_obj(files[i]);
                check_same_topology(frame, first, files[i], files[0]);
                std::copy(frame.positions.begin(), frame.positions.end(), seq.frame(uint32_t(i)));
            } catch (...) {
                errors[i] = std::current_exception();
                failed = true;
            }
        }
    };
    const size_t threads = std::clamp<size_t>(std::thread::hardware_concurrency(), 1, files.size());
    std::vector<std::thread> pool;
    for (size_t t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
    for (const std::exception_ptr& e : errors)
        if (e) std::rethrow_exception(e);
    return seq;
}

MeshSequence read_obj_text(const std::string& text, const std::string& name) {
    ObjFrame frame = parse_obj_text(text, name);
    MeshSequence seq;
    seq.name = fs::path(name).stem().string();
    seq.vertex_count = uint32_t(frame.positions.size() / 3);
    seq.frame_count = 1;
    seq.triangles = std::move(frame.triangles);
    seq.positions = std::move(frame.positions);
    return seq;
}

MeshSequence read_obj(const std::string& path) {
    MeshSequence seq = read_obj_text(read_text_file(path), path);
    return seq;
}

void write_obj_sequence(const MeshSequence& seq, const std::string& dir) {
    fs::create_directories(dir);
    for (uint32_t f = 0; f < seq.frame_count; ++f) {
        const fs::path path = fs::path(dir) / frame_file_name(f);
        std::FILE* out = std::fopen(path.c_str(), "wb");
        if (!out) throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(errno));
        std::fprintf(out, "# %s frame %u of %u\n", seq.name.c_str(), f + 1, seq.frame_count);
        const float* p = seq.frame(f);
        for (uint32_t v = 0; v < seq.vertex_count; ++v)
            std::fprintf(out, "v %.9g %.9g %.9g\n", p[3 * v], p[3 * v + 1], p[3 * v + 2]);
        for (size_t t = 0; t + 2 < seq.triangles.size(); t += 3)
            std::fprintf(out, "f %u %u %u\n", seq.triangles[t] + 1, seq.triangles[t + 1] + 1, seq.triangles[t + 2] + 1);
        const bool ok = !std::ferror(out);
        if (std::fclose(out) != 0 || !ok) throw std::runtime_error("cannot write " + path.string());
    }
    // Frames left over from writing a longer sequence to the same folder would be read back.
    uint32_t stale = seq.frame_count;
    while (fs::remove(fs::path(dir) / frame_file_name(stale))) ++stale;
}

}   // namespace motex
