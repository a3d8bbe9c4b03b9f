// The upload-and-build job: a source animation uploaded with PUT /v1/textures/{id} (a .glb or a
// tar of .obj frames) is staged in a fresh folder of the temp directory and built into a .mtex
// by a JobQueue worker, then put in the Library. No HTTP here: server/uploads.cpp reads the
// request and maps the errors.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/io/load_limits.h"
#include "server/jobs.h"
#include "server/library.h"
#include "server/streaming.h"

namespace motex::server {

enum class UploadKind { Glb, ObjTar };

class UploadBuilder {
public:
    struct Deps {
        JobQueue& jobs;
        Library& library;
        Shutdown& shutdown;   // a build stops at its next progress report
        std::function<void(const std::string&)> log;
        int build_threads = 0;   // per build (0: all cores)
        LoadLimits limits;       // what one upload may make the builder allocate (--max-upload-*)
    };
    explicit UploadBuilder(Deps deps) : d_(std::move(deps)) {}

    // Stages `body` (extracting a tar: TarError, nothing kept) and queues the build of texture
    // `id` at `fps`. The staging folder is removed after the build, or when the queue drops it.
    std::shared_ptr<Job> submit(const std::string& id, std::vector<uint8_t> body, UploadKind kind, double fps);

private:
    Deps d_;
};

}   // namespace motex::server
