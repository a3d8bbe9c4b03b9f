#include "server/upload_build.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "core/offline/build.h"
#include "core/format/error.h"
#include "core/io/load_animation.h"
#include "core/offline/mtex_file.h"
#include "server/secure_random.h"
#include "server/tar_reader.h"

namespace fs = std::filesystem;

namespace motex::server {

std::shared_ptr<Job> UploadBuilder::submit(const std::string& tid, std::vector<uint8_t> body, UploadKind kind,
                                           double fps) {
    const bool glb = kind == UploadKind::Glb;
    fs::path work = fs::temp_directory_path() / (upload_dir_prefix() + random_hex(8));
    fs::create_directories(work);
    fs::path input;
    try {
        if (glb) {
            input = work / (tid + ".glb");
            std::ofstream f(input, std::ios::binary);
            f.write(reinterpret_cast<const char*>(body.data()), std::streamsize(body.size()));
            if (!f) throw std::runtime_error("cannot write " + input.string());
        } else {
            input = work / tid;
            fs::create_directories(input);
            extract_obj_tar(body, input);   // TarError: mapped to 400 bad_archive by the router
        }
    } catch (...) {
        std::error_code ec;
        fs::remove_all(work, ec);
        throw;
    }
    body.clear();
    body.shrink_to_fit();
    int build_threads = d_.build_threads;
    // The folder goes with the job function: after the build, or unrun when the queue drops it.
    struct Cleanup {
        fs::path p;
        ~Cleanup() {
            std::error_code ec;
            fs::remove_all(p, ec);
        }
    };
    auto cleanup = std::shared_ptr<Cleanup>(new Cleanup{work});   // no temporary: its destructor would remove it
    auto job = d_.jobs.submit(tid, [this, tid, work, input, fps, build_threads, limits = d_.limits, cleanup](Job& jb) {
        jb.set_stage("load", 0);
        LoadOptions opts;
        opts.fps = float(fps);
        opts.limits = limits;   // a .glb's external buffers: only files in `work`
        MeshSequence seq;
        try {
            seq = load_animation(input.string(), opts);
        } catch (const InputError& e) {
            // Name the file as uploaded (relative to the upload), not where it was unpacked.
            throw InputError(fs::path(e.file()).lexically_relative(work).string(), e.location(), e.message());
        }
        if (seq.name.empty()) seq.name = tid;
        jb.set_stage("build", 0.05);
        BuildParams params;
        params.threads = build_threads;
        MtexContents contents =
            build_texture(seq, params, [this, &jb](std::string_view stage, double done, double total) {
                double frac = total > 0 ? std::clamp(done / total, 0.0, 1.0) : 0.0;
                jb.set_stage(stage, 0.05 + 0.85 * frac);
                return !d_.shutdown.stopping();
            });
        jb.set_stage("write", 0.92);
        auto e = d_.library.put(tid, serialize_mtex(contents));
        d_.log("library: built " + tid + " version " + e->texture->version());
    });
    d_.log("job " + job->id() + ": building " + tid + " from " + (glb ? "glb" : "tar of obj"));
    return job;
}

}   // namespace motex::server
