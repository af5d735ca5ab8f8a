// PACE_BATCH_CLONES: an AVX2 clone of a batch kernel beside the x86-64 baseline one, picked at load time.
//
// The project builds for the x86-64 baseline (SSE2: four floats a vector). The planner's batch loops are
// plain loops over arrays that GCC vectorises at any width; with this attribute GCC also compiles an AVX2
// version (eight floats) and the loader picks it on CPUs that have AVX2. "avx2" alone does not enable FMA,
// and the files that use it are compiled with -ffp-contract=off (planner/CMakeLists.txt: a new file using it
// must be added there), so both clones do the same IEEE operations in the same
// order: their results are equal bit for bit, and closed-loop runs reproduce from one CPU to the other.
// (The noise kernel's x86-64-v3 clone, noise.cpp, uses FMA; its noise may differ in the last bits.)
// Off under AddressSanitizer, where ifunc resolvers run before the runtime is up, and off the x86-64 GCC
// toolchains.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__has_attribute)
#if __has_attribute(target_clones) && !defined(__SANITIZE_ADDRESS__)
#define PACE_BATCH_CLONES __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef PACE_BATCH_CLONES
#define PACE_BATCH_CLONES
#endif
