#include "base/echo.h"

#include "absl/strings/str_cat.h"

namespace viab::base {

std::string Echo(absl::string_view value) {
  if (value.size() <= kMaxEcho) return std::string(value);
  size_t cut = kMaxEcho;
  // Not inside a multi-byte character: continuation bytes are 10xxxxxx.
  while (cut > 0 && (static_cast<unsigned char>(value[cut]) & 0xC0) == 0x80) --cut;
  return absl::StrCat(value.substr(0, cut), "... (", value.size(), " bytes)");
}

}  // namespace viab::base
