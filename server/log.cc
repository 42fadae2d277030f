#include "server/log.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <mutex>

#include "absl/strings/str_cat.h"

namespace viab::server {

namespace {

std::atomic<LogFormat> g_format{LogFormat::kText};
std::atomic<int> g_fd{2};
std::mutex g_write_mu;

const char* LevelName(LogLevel l) {
  switch (l) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarn:
      return "warn";
    case LogLevel::kError:
      break;
  }
  return "error";
}

std::string Rfc3339(int64_t unix_millis) {
  const time_t secs = static_cast<time_t>(unix_millis / 1000);
  struct tm tm;
  gmtime_r(&secs, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(unix_millis % 1000));
  return buf;
}

void AppendJsonString(absl::string_view s, std::string* out) {
  out->push_back('"');
  for (unsigned char c : s) {
    switch (c) {
      case '"':
        out->append("\\\"");
        break;
      case '\\':
        out->append("\\\\");
        break;
      case '\n':
        out->append("\\n");
        break;
      case '\r':
        out->append("\\r");
        break;
      case '\t':
        out->append("\\t");
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out->append(buf);
        } else {
          out->push_back(static_cast<char>(c));
        }
    }
  }
  out->push_back('"');
}

// logfmt: bare when the value has no space, quote, '=' or control character; otherwise
// quoted with the same escapes as JSON, so a line always splits back into its pairs.
void AppendTextValue(absl::string_view s, std::string* out) {
  bool plain = !s.empty();
  for (unsigned char c : s) {
    if (c <= ' ' || c == '"' || c == '=' || c == '\\' || c == 0x7f) {
      plain = false;
      break;
    }
  }
  if (plain) {
    out->append(s.data(), s.size());
  } else {
    AppendJsonString(s, out);
  }
}

// A key is written as given when it is a plain identifier; anything else becomes '_'s so a
// bad key cannot break the line's structure.
std::string SafeKey(absl::string_view k) {
  std::string out(k);
  for (char& c : out) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.';
    if (!ok) c = '_';
  }
  return out.empty() ? "_" : out;
}

}  // namespace

LogValue::LogValue(double v) : bare_(true) {
  if (std::isfinite(v)) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    text_ = buf;
  } else {
    // JSON has no NaN or Inf: write them as strings.
    text_ = std::isnan(v) ? "NaN" : (v > 0 ? "+Inf" : "-Inf");
    bare_ = false;
  }
}

absl::StatusOr<LogFormat> ParseLogFormat(absl::string_view s) {
  if (s == "text") return LogFormat::kText;
  if (s == "json") return LogFormat::kJson;
  return absl::InvalidArgumentError(
      absl::StrCat("--log-format: must be 'text' or 'json', got '", s, "'"));
}

void SetLogFormat(LogFormat format) { g_format.store(format); }
void SetLogFd(int fd) { g_fd.store(fd); }

std::string FormatLogLine(LogFormat format, LogLevel level, absl::string_view event,
                          absl::string_view msg, LogFields fields, int64_t unix_millis) {
  std::string line;
  line.reserve(128);
  if (format == LogFormat::kJson) {
    absl::StrAppend(&line, "{\"time\":\"", Rfc3339(unix_millis), "\",\"level\":\"",
                    LevelName(level), "\",\"event\":");
    AppendJsonString(event, &line);
    line.append(",\"msg\":");
    AppendJsonString(msg, &line);
    for (const auto& [key, value] : fields) {
      line.push_back(',');
      AppendJsonString(SafeKey(key), &line);
      line.push_back(':');
      if (value.bare()) {
        line.append(value.text());
      } else {
        AppendJsonString(value.text(), &line);
      }
    }
    line.push_back('}');
    return line;
  }
  absl::StrAppend(&line, "time=", Rfc3339(unix_millis), " level=", LevelName(level), " event=");
  AppendTextValue(event, &line);
  line.append(" msg=");
  AppendTextValue(msg, &line);
  for (const auto& [key, value] : fields) {
    absl::StrAppend(&line, " ", SafeKey(key), "=");
    AppendTextValue(value.text(), &line);
  }
  return line;
}

void Log(LogLevel level, absl::string_view event, absl::string_view msg, LogFields fields) {
  const int64_t now = std::chrono::duration_cast<std::chrono::milliseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  std::string line = FormatLogLine(g_format.load(), level, event, msg, fields, now);
  line.push_back('\n');
  std::lock_guard<std::mutex> lock(g_write_mu);
  const int fd = g_fd.load();
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = write(fd, line.data() + done, line.size() - done);
    if (n <= 0) break;  // nowhere to report a failing log; drop the line
    done += static_cast<size_t>(n);
  }
}

}  // namespace viab::server
