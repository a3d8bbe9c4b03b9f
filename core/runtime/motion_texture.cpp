// MotionTexture: opening an image (mmap, or bytes in memory) and reading its parts. What the
// constructor checks is in motion_texture_read.cpp.
#include "core/runtime/motion_texture.h"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <stdexcept>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/format/error.h"

namespace motex {

struct MotionTexture::Storage {
    std::span<const uint8_t> bytes;
    std::vector<uint8_t> owned;   // from_bytes
    void* map = nullptr;          // open
    size_t map_size = 0;

    Storage() = default;
    Storage(const Storage&) = delete;
    Storage& operator=(const Storage&) = delete;
    ~Storage() {
        if (map) ::munmap(map, map_size);
    }
};

MotionTexture::MotionTexture(std::shared_ptr<Storage> storage, const std::string& source)
    : storage_(std::move(storage)), bytes_(storage_->bytes) {
    read(source);   // motion_texture_read.cpp
}

std::shared_ptr<const MotionTexture> MotionTexture::open(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw InputError(path, "", std::string("cannot open: ") + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        const int err = errno;
        ::close(fd);
        throw InputError(path, "", S_ISREG(st.st_mode) ? std::strerror(err) : "not a regular file");
    }
    auto storage = std::make_shared<Storage>();
    const size_t size = size_t(st.st_size);
    if (size > 0) {   // mmap of 0 bytes fails; the constructor reports the short file
        // MAP_POPULATE: the hash check reads every page anyway.
        void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
        if (map == MAP_FAILED) {
            const int err = errno;
            ::close(fd);
            throw InputError(path, "", std::string("cannot map: ") + std::strerror(err));
        }
        storage->map = map;
        storage->map_size = size;
        storage->bytes = {static_cast<const uint8_t*>(map), size};
    }
    ::close(fd);
    return std::make_shared<const MotionTexture>(std::move(storage), path);
}

std::shared_ptr<const MotionTexture> MotionTexture::from_bytes(std::vector<uint8_t> bytes, const std::string& source) {
    auto storage = std::make_shared<Storage>();
    storage->owned = std::move(bytes);
    storage->bytes = storage->owned;
    return std::make_shared<const MotionTexture>(std::move(storage), source);
}

namespace {

// Buffer f of a blob section indexed by an offset table of frame_count + 1 entries.
std::span<const uint8_t> blob(std::span<const uint8_t> data, std::span<const uint64_t> offsets, uint32_t f,
                              const char* what) {
    if (size_t(f) + 1 >= offsets.size())
        throw std::out_of_range(std::string(what) + ": frame " + std::to_string(f) + " out of range");
    return data.subspan(offsets[f], offsets[f + 1] - offsets[f]);
}

}   // namespace

std::span<const uint8_t> MotionTexture::encoded_frame(uint32_t f) const {
    return blob(encoded_frames_, frame_offsets_, f, "encoded_frame");
}

std::span<const uint8_t> MotionTexture::encoded_key(uint32_t f) const {
    if (!has_grid()) throw std::logic_error("texture " + name_ + " has no delta frames");
    return blob(keys_, key_offsets_, f, "encoded_key");
}

std::span<const uint8_t> MotionTexture::encoded_step(uint32_t f) const {
    if (!has_grid()) throw std::logic_error("texture " + name_ + " has no delta frames");
    return blob(steps_, step_offsets_, f, "encoded_step");
}

std::span<const Transition> MotionTexture::transitions_from(uint32_t f) const {
    if (f >= frame_count_) throw std::out_of_range("transitions_from: frame " + std::to_string(f) + " out of range");
    return transitions_.subspan(transition_index_[f], transition_index_[f + 1] - transition_index_[f]);
}

}   // namespace motex
