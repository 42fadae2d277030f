#ifndef VIAB_BASE_AXIS_VALUE_H_
#define VIAB_BASE_AXIS_VALUE_H_

// AXIS=VALUE items, as the command lines take a state or a slice position ("--at h=10015").

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace viab::base {

// "h=10015" -> {"h", 10015}. The axis is the text before the first '=' and must not be empty;
// the value is the rest and must be a finite number ("1e2" is; "abc", "1=2", "nan" and "inf"
// are not). An InvalidArgument error quotes the item: "'h=abc': expected AXIS=VALUE with a
// finite number". Callers prefix the flag ("--at ").
absl::StatusOr<std::pair<std::string, double>> ParseAxisValue(absl::string_view item);

// Every item parsed as above, by axis name. An axis given twice is an error naming the second
// item: both values cannot be meant.
absl::StatusOr<std::map<std::string, double>> ParseAxisValues(
    const std::vector<std::string>& items);

}  // namespace viab::base

#endif  // VIAB_BASE_AXIS_VALUE_H_
