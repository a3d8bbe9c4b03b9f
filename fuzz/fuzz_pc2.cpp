// The PC2 reader (core/io/pc2.h). Its topology OBJ has as many vertices as the input's header
// claims (up to 4096), so inputs get past the vertex-count check to the sample data.
#include <cstring>
#include <set>
#include <sstream>

#include "core/format/error.h"
#include "core/io/pc2.h"
#include "fuzz/fuzz_support.h"

namespace {

std::string topology(int32_t points) {
    static std::set<int32_t> written;
    const std::string name = "topology-" + std::to_string(points) + ".obj";
    if (written.insert(points).second) {
        std::ostringstream obj;
        for (int32_t i = 0; i < points; ++i) obj << "v " << i << " " << (i % 2) << " 0\n";
        for (int32_t i = 0; i + 2 < points; i += 3) obj << "f " << i + 1 << " " << i + 2 << " " << i + 3 << "\n";
        motex::fuzz::write_file(name, obj.str());
    }
    return (motex::fuzz::temp_dir() / name).string();
}

}   // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    int32_t points = 12;
    if (size >= 20) std::memcpy(&points, data + 16, 4);
    if (points < 3 || points > 4096) points = 12;
    const std::string path = motex::fuzz::write_file("in.pc2", std::span<const uint8_t>(data, size));
    try {
        motex::MeshSequence s = motex::read_pc2(path, topology(points), 30);
        motex::validate(s, path);
    } catch (const motex::InputError&) {}
    return 0;
}
