// Compile a region of functions for an instruction set the build does not assume (run-time
// dispatch, as meshoptimizer does): every function defined between MOTEX_TARGET_PUSH("avx2,fma")
// and MOTEX_TARGET_POP may use those instructions; code outside, including the standard library
// it calls, stays portable. Include what the region uses (std headers, <immintrin.h>) BEFORE the
// push, so their inline functions are not recompiled for the target.
#pragma once

#if defined(__x86_64__) || defined(__i386__)
#define MOTEX_X86 1
#else
#define MOTEX_X86 0
#endif

#if defined(__clang__)
#define MOTEX_TARGET_PUSH(isa) \
    _Pragma(MOTEX_TARGET_STR(clang attribute push(__attribute__((target(isa))), apply_to = function)))
#define MOTEX_TARGET_POP _Pragma("clang attribute pop")
#elif defined(__GNUC__)
#define MOTEX_TARGET_PUSH(isa) _Pragma("GCC push_options") _Pragma(MOTEX_TARGET_STR(GCC target(isa)))
#define MOTEX_TARGET_POP _Pragma("GCC pop_options")
#else
#error "run-time ISA dispatch needs GCC or clang"
#endif
#define MOTEX_TARGET_STR(x) #x
