// viabd's structured log: one line per event on stderr, either logfmt-style key=value text
// (the default, for a terminal) or one JSON object per line (--log-format=json, for a log
// collector). Every line has time (UTC, RFC 3339 with milliseconds), level, event (a stable
// snake_case name to filter on), msg (a sentence for a human) and the event's own fields.
//
// Lines are written with one write(2) each under a mutex, so lines of concurrent threads never
// interleave.
#ifndef VIAB_SERVER_LOG_H_
#define VIAB_SERVER_LOG_H_

#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace viab::server {

enum class LogFormat { kText, kJson };
enum class LogLevel { kDebug, kInfo, kWarn, kError };

// "text" or "json"; INVALID_ARGUMENT otherwise.
absl::StatusOr<LogFormat> ParseLogFormat(absl::string_view s);
void SetLogFormat(LogFormat format);
// Lines go to this file descriptor (2 by default); tests point it elsewhere.
void SetLogFd(int fd);

// A field's value: a string (quoted as needed) or a number / boolean (written bare).
class LogValue {
 public:
  LogValue(absl::string_view s) : text_(s), bare_(false) {}         // NOLINT: implicit by design
  LogValue(const char* s) : text_(s), bare_(false) {}               // NOLINT
  LogValue(const std::string& s) : text_(s), bare_(false) {}        // NOLINT
  LogValue(int v) : text_(std::to_string(v)), bare_(true) {}        // NOLINT
  LogValue(long v) : text_(std::to_string(v)), bare_(true) {}       // NOLINT
  LogValue(long long v) : text_(std::to_string(v)), bare_(true) {}  // NOLINT
  LogValue(unsigned long v) : text_(std::to_string(v)), bare_(true) {}       // NOLINT
  LogValue(unsigned long long v) : text_(std::to_string(v)), bare_(true) {}  // NOLINT
  LogValue(unsigned v) : text_(std::to_string(v)), bare_(true) {}            // NOLINT
  LogValue(double v);                                                        // NOLINT
  LogValue(bool v) : text_(v ? "true" : "false"), bare_(true) {}             // NOLINT

  const std::string& text() const { return text_; }
  bool bare() const { return bare_; }

 private:
  std::string text_;
  bool bare_;
};

using LogFields = std::initializer_list<std::pair<absl::string_view, LogValue>>;

// Formats one line (no trailing newline) without writing it: what the tests check.
std::string FormatLogLine(LogFormat format, LogLevel level, absl::string_view event,
                          absl::string_view msg, LogFields fields, int64_t unix_millis);

void Log(LogLevel level, absl::string_view event, absl::string_view msg, LogFields fields = {});

inline void LogInfo(absl::string_view event, absl::string_view msg, LogFields fields = {}) {
  Log(LogLevel::kInfo, event, msg, fields);
}
inline void LogWarn(absl::string_view event, absl::string_view msg, LogFields fields = {}) {
  Log(LogLevel::kWarn, event, msg, fields);
}
inline void LogError(absl::string_view event, absl::string_view msg, LogFields fields = {}) {
  Log(LogLevel::kError, event, msg, fields);
}

}  // namespace viab::server

#endif  // VIAB_SERVER_LOG_H_
