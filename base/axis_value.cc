#include "base/axis_value.h"

#include <cmath>

#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "base/status_macros.h"

namespace viab::base {

absl::StatusOr<std::pair<std::string, double>> ParseAxisValue(absl::string_view item) {
  const size_t eq = item.find('=');
  if (eq == absl::string_view::npos) {
    return absl::InvalidArgumentError(absl::StrCat("'", item, "': expected AXIS=VALUE"));
  }
  if (eq == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("'", item, "': expected AXIS=VALUE (the axis name is empty)"));
  }
  double value = 0;
  // SimpleAtod takes "nan" and "inf", which no axis can hold; a second '=' leaves text that
  // is not a number, so "h=1=2" is refused here too.
  if (!absl::SimpleAtod(item.substr(eq + 1), &value) || !std::isfinite(value)) {
    return absl::InvalidArgumentError(
        absl::StrCat("'", item, "': expected AXIS=VALUE with a finite number"));
  }
  return std::make_pair(std::string(item.substr(0, eq)), value);
}

absl::StatusOr<std::map<std::string, double>> ParseAxisValues(
    const std::vector<std::string>& items) {
  std::map<std::string, double> out;
  for (const std::string& item : items) {
    ASSIGN_OR_RETURN(auto kv, ParseAxisValue(item));
    if (!out.insert(std::move(kv)).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("'", item, "': axis '", item.substr(0, item.find('=')), "' given twice"));
    }
  }
  return out;
}

}  // namespace viab::base
