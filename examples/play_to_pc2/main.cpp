// play_to_pc2 TEXTURE.mtex SEED FRAMES OUT.pc2: plays FRAMES frames of TEXTURE from SEED with
// libmotex and writes them as a PC2 point cache (the same bytes as `motex synth --seed SEED
// --frames FRAMES --space world -o OUT.pc2`: libmotex plays the texture's world-space positions;
// for a glTF source with a node transform, motex synth's default is the mesh's local space).
// PC2 is little-endian, as this machine is assumed to be.
#include <motex/motex.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

template <class T>
static void put(std::ofstream& out, T value) {
    out.write(reinterpret_cast<const char*>(&value), sizeof value);
}

int main(int argc, char** argv) {
    if (argc != 5) {
        std::fprintf(stderr, "usage: play_to_pc2 TEXTURE.mtex SEED FRAMES OUT.pc2\n");
        return 2;
    }
    try {
        const motex::api::Texture texture = motex::api::Texture::open(argv[1]);
        const motex::api::TextureInfo info = texture.info();
        motex::api::Player player = motex::api::Player::from_seed(texture, std::stoull(argv[2]));
        const int32_t frames = std::stoi(argv[3]);
        std::vector<float> xyz(size_t(info.vertices) * 3);

        std::ofstream out(argv[4], std::ios::binary);
        out.write("POINTCACHE2", 12);   // 11 characters and the terminating 0
        put<int32_t>(out, 1);           // version
        put<int32_t>(out, int32_t(info.vertices));
        put<float>(out, 0.0f);   // start frame
        put<float>(out, 1.0f);   // sample rate: one sample per frame
        put<int32_t>(out, frames);
        for (int32_t i = 0; i < frames; ++i) {
            player.next(xyz.data(), xyz.size());
            out.write(reinterpret_cast<const char*>(xyz.data()), std::streamsize(xyz.size() * sizeof(float)));
        }
        if (!out.flush()) throw std::runtime_error(std::string("cannot write ") + argv[4]);
        std::printf("%d frames of %s (%u vertices, %.0f fps) -> %s\n", frames, info.name.c_str(), info.vertices,
                    double(info.fps), argv[4]);
        return 0;
    } catch (const std::exception& e) {   // motex::api::Error, or a bad number argument
        std::fprintf(stderr, "play_to_pc2: %s\n", e.what());
        return 1;
    }
}
