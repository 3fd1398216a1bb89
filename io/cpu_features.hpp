// Whether the kernels with an AVX-512 form (the 2D pair forces, ContactKernel; the 2D contact
// stress's boxes, coarsegrain/planar_contact.cpp) run it: where the CPU and the operating system
// do, unless the environment says GRANFLOW_AVX512=0, which keeps the build's own vectors
// (x86-64-v3: AVX2). The paths give the same values in the engine and agree to rounding in the
// contact stress; the switch is there to compare them side by side on one machine.
#pragma once

#include <cstdlib>
#include <cstring>
#include <string>

namespace granflow {

inline constexpr const char* kAvx512Variable = "GRANFLOW_AVX512";

// An error message when GRANFLOW_AVX512 holds something other than 0 or 1, else empty.
inline std::string avx512_setting_error() {
  const char* s = std::getenv(kAvx512Variable);
  if (s == nullptr || std::strcmp(s, "0") == 0 || std::strcmp(s, "1") == 0) return {};
  return std::string(kAvx512Variable) + "='" + s +
         "': allowed 0 (the build's vectors, AVX2) or 1 (AVX-512 where the CPU runs it, the "
         "default)";
}

// True where AVX-512 may be used: the CPU runs it and GRANFLOW_AVX512 is not 0.
inline bool avx512_allowed() {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  const char* s = std::getenv(kAvx512Variable);
  if (s != nullptr && std::strcmp(s, "0") == 0) return false;
  // libgcc's check includes the operating system's saving of the AVX-512 registers.
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f");
#else
  return false;
#endif
}

}  // namespace granflow
