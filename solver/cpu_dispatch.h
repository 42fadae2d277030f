// Run-time dispatch of the solver's hot loops (docs/performance.md, "Portable builds").
//
// A portable build (the default, VIAB_NATIVE=OFF) compiles everything for the x86-64-v2
// baseline (VIAB_MARCH) and defines VIAB_CPU_DISPATCH for viab_solver. A function marked
// VIAB_CPU_CLONES is then compiled three times, for x86-64-v4 (AVX-512 F/BW/CD/DQ/VL), for
// x86-64-v3 (AVX2, FMA, BMI) and for the baseline, and the dynamic loader picks one per process
// from the CPU it runs on (GCC function multiversioning: an ifunc resolver over the CPU's
// feature levels, __builtin_cpu_supports("x86-64-v4")). What such a function calls must be
// inlined into it to run in the clone's instruction set: mark those VIAB_ALWAYS_INLINE.
// A native build (VIAB_NATIVE=ON, -march=native) has no clones: everything is built for the
// build machine already.
//
// The clones compute the same thing: the sources they are built from use -ffp-contract=off
// (solver/CMakeLists.txt), so no clone fuses a multiply and an add that another does not, and
// every lane operation is IEEE single precision in each. Kernels are bit-identical whichever
// clone runs (tests/deploy/qemu_test.sh runs the same solve on CPUs without AVX-512 and AVX2).
#ifndef VIAB_SOLVER_CPU_DISPATCH_H_
#define VIAB_SOLVER_CPU_DISPATCH_H_

#if defined(VIAB_CPU_DISPATCH)
#define VIAB_CPU_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define VIAB_CPU_CLONES
#endif

#define VIAB_ALWAYS_INLINE inline __attribute__((always_inline))

namespace viab {

// The instruction set the VIAB_CPU_CLONES functions run in this process: "x86-64-v4",
// "x86-64-v3" or "baseline" (the resolver's choice, asked the same way), or "static" in a build
// without clones (native, or not x86-64 with GCC: the build's flags decide). Part of the fast
// scheme's description, so a kernel file says which code computed it.
const char* DispatchedIsa();

}  // namespace viab

#endif  // VIAB_SOLVER_CPU_DISPATCH_H_
