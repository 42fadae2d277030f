// A kind's names as one table, so a name and its parse cannot drift apart: used for the
// solver's kinds (kinds.cc), the grid's boundaries and the feedback rules.
#ifndef VIAB_SOLVER_NAME_TABLE_H_
#define VIAB_SOLVER_NAME_TABLE_H_

#include <cstddef>
#include <string>
#include <utility>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace viab {

template <typename Kind, size_t N>
struct NameTable {
  std::pair<Kind, const char*> entries[N];

  const char* Name(Kind k) const {
    for (const auto& [kind, name] : entries) {
      if (kind == k) return name;
    }
    return "?";
  }
  // INVALID_ARGUMENT naming `what`, the name and the names known.
  absl::StatusOr<Kind> Parse(absl::string_view name, const char* what) const {
    std::string known;
    for (const auto& [kind, n] : entries) {
      if (name == n) return kind;
      absl::StrAppend(&known, known.empty() ? "" : ", ", n);
    }
    return absl::InvalidArgumentError(absl::StrCat(what, " '", name, "': expected one of ", known));
  }
};

}  // namespace viab

#endif  // VIAB_SOLVER_NAME_TABLE_H_
