#include "solver/cpu_dispatch.h"

namespace viab {

const char* DispatchedIsa() {
#if defined(VIAB_CPU_DISPATCH)
  // The order of the resolver GCC writes for VIAB_CPU_CLONES' target_clones.
  __builtin_cpu_init();
  if (__builtin_cpu_supports("x86-64-v4")) return "x86-64-v4";
  if (__builtin_cpu_supports("x86-64-v3")) return "x86-64-v3";
  return "baseline";
#else
  return "static";
#endif
}

}  // namespace viab
