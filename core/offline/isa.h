// Instruction sets the hot loops are compiled for, and which one runs: the widest the CPU and
// the OS support (cpuid + xgetbv, through the compiler's __builtin_cpu_supports), so one
// portable binary (-DMOTEX_NATIVE=OFF, the Docker image) runs the AVX-512 or AVX2 kernel where
// they exist. MOTEX_ISA=scalar|avx2|avx512 in the environment caps the choice (benchmarks,
// tests of each path, a CPU that misreports).
#pragma once
#include <optional>
#include <string_view>

namespace motex {

enum class Isa { Scalar, Avx2, Avx512 };

const char* to_string(Isa isa);
std::optional<Isa> parse_isa(std::string_view name);   // "scalar", "avx2", "avx512"
bool isa_supported(Isa isa);                           // by this CPU and OS (Scalar: always)
// The widest supported ISA, capped by MOTEX_ISA (read once). An unknown MOTEX_ISA value throws
// std::invalid_argument naming the accepted ones.
Isa best_isa();

}   // namespace motex
