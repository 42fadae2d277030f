// libFuzzer target: the kernel-file loader (ReadKernel), which viabd runs on every file that
// appears in its store. The input is written to a temporary file (HDF5 reads files) and read
// back; a file that reads must be self-consistent (one value per grid node, as many
// candidate values as the model's components).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "solver/kernel_io.h"

namespace {

std::string TempPath() {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/viab-kernel-fuzz-" + std::to_string(getpid()) + ".h5";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = TempPath();
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  absl::StatusOr<viab::Kernel> k = viab::ReadKernel(path);
  if (k.ok() && static_cast<int64_t>(k->values.size()) != k->grid.size()) {
    std::fprintf(stderr, "ReadKernel accepted %zu values for %lld nodes\n", k->values.size(),
                 static_cast<long long>(k->grid.size()));
    std::abort();
  }
  std::remove(path.c_str());
  return 0;
}
