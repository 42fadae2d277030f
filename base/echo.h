#ifndef VIAB_BASE_ECHO_H_
#define VIAB_BASE_ECHO_H_

// Input quoted back in an error message. A caller's value may be megabytes long (a kernel
// name, a job id, a spec's label): echoed whole it makes the error itself too big to deliver
// (gRPC's "metadata size exceeds limit" instead of the real one). Every echo of a caller's
// string goes through Echo.

#include <cstddef>
#include <string>

#include "absl/strings/string_view.h"

namespace viab::base {

// Bytes of the value an echo keeps.
constexpr size_t kMaxEcho = 64;

// `value` itself when it has at most kMaxEcho bytes; otherwise its first kMaxEcho bytes (cut
// at a UTF-8 character's start) and "... (N bytes)".
std::string Echo(absl::string_view value);

}  // namespace viab::base

#endif  // VIAB_BASE_ECHO_H_
