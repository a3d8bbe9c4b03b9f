#include "core/offline/isa.h"

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "core/offline/target_region.h"

namespace motex {

const char* to_string(Isa isa) {
    switch (isa) {
        case Isa::Avx512: return "avx512";
        case Isa::Avx2: return "avx2";
        case Isa::Scalar: break;
    }
    return "scalar";
}

std::optional<Isa> parse_isa(std::string_view name) {
    for (Isa i : {Isa::Scalar, Isa::Avx2, Isa::Avx512})
        if (name == to_string(i)) return i;
    return std::nullopt;
}

bool isa_supported(Isa isa) {
#if MOTEX_X86
    // libgcc / compiler-rt check the OS's xgetbv state too, not only the cpuid bits.
    __builtin_cpu_init();
    switch (isa) {
        case Isa::Avx512: return __builtin_cpu_supports("avx512f") && isa_supported(Isa::Avx2);
        case Isa::Avx2:   // the kernels count reversals with popcnt (every AVX2 CPU has it)
            return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("popcnt");
        case Isa::Scalar: return true;
    }
    return false;
#else
    return isa == Isa::Scalar;
#endif
}

namespace {
Isa choose() {
    Isa cap = Isa::Avx512;
    if (const char* env = std::getenv("MOTEX_ISA"); env && *env) {
        const auto parsed = parse_isa(env);
        if (!parsed) throw std::invalid_argument("MOTEX_ISA=" + std::string(env) + ": expected scalar, avx2 or avx512");
        cap = *parsed;
    }
    for (Isa i : {Isa::Avx512, Isa::Avx2})
        if (int(i) <= int(cap) && isa_supported(i)) return i;
    return Isa::Scalar;
}
}   // namespace

Isa best_isa() {
    static const Isa isa = choose();   // a bad MOTEX_ISA throws here, and again on the next call
    return isa;
}

}   // namespace motex
