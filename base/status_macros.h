#ifndef VIAB_BASE_STATUS_MACROS_H_
#define VIAB_BASE_STATUS_MACROS_H_

// The one way this tree propagates an absl::Status: early return of the first error.
//
//   RETURN_IF_ERROR(expr);        expr is an absl::Status; a failure is returned as is.
//   ASSIGN_OR_RETURN(lhs, expr);  expr is an absl::StatusOr<T>; a failure returns its status,
//                                 otherwise its value is moved into lhs, which may declare a
//                                 variable ("auto x", "std::string s") or name an existing one.
//
// Both work in any function that returns absl::Status or absl::StatusOr<U>. They are macros
// (and so outside every namespace) because only a macro can return from the caller. Neither
// adds context to the message: where the caller knows more (a flag, a file), it should say so
// by hand rather than through these. ASSIGN_OR_RETURN expands to more than one statement, so
// it cannot be the body of an unbraced if/else, and a lhs with a top-level comma
// ("std::pair<int, int> p") needs `auto` or a typedef.

#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define RETURN_IF_ERROR(expr)                                                     \
  do {                                                                            \
    if (::absl::Status viab_status_macro_s = (expr); !viab_status_macro_s.ok()) { \
      return viab_status_macro_s;                                                 \
    }                                                                             \
  } while (false)

#define ASSIGN_OR_RETURN(lhs, expr) \
  VIAB_ASSIGN_OR_RETURN_IMPL_(VIAB_STATUS_MACRO_CONCAT_(viab_status_macro_or_, __LINE__), lhs, expr)

// Implementation details: a variable named after the line, so that two uses in one scope do
// not collide.
#define VIAB_STATUS_MACRO_CONCAT_INNER_(a, b) a##b
#define VIAB_STATUS_MACRO_CONCAT_(a, b) VIAB_STATUS_MACRO_CONCAT_INNER_(a, b)
#define VIAB_ASSIGN_OR_RETURN_IMPL_(statusor, lhs, expr)   \
  auto statusor = (expr);                                  \
  if (!statusor.ok()) return std::move(statusor).status(); \
  lhs = *std::move(statusor)

#endif  // VIAB_BASE_STATUS_MACROS_H_
