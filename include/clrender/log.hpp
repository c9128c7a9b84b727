#pragma once
/// \file log.hpp
/// Where the library's warnings go. The library never writes to std::cerr:
/// a reader that accepts a file with a doubt (a rotated grid, trailing bytes,
/// an unknown spacing) hands a LogMessage to the Log named in its
/// ReadOptions, or, without one, to the process-wide callback set with
/// set_log_callback (none by default: the warning is dropped).

#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace clrender {

/// One warning: `source` names what it is about (the file's path), `text`
/// says what, in one line without the source.
struct LogMessage {
  std::string source;
  std::string text;
};

/// "SOURCE: warning: TEXT" (no newline), the form the CLI prints.
std::string to_string(const LogMessage& message);

using LogCallback = std::function<void(const LogMessage&)>;

/// A sink for warnings, handed to readers in ReadOptions. Default-constructed
/// it collects them (messages()); made with a callback it forwards each one
/// to it instead. Thread-safe: several threads may warn into one Log at once,
/// and its callback is never called by two threads at once, so it needs no
/// lock of its own; it runs on the warning thread, under the Log's lock, so
/// it must not call the same Log. Not copyable or movable (ReadOptions
/// holds a pointer to it).
class Log {
 public:
  Log() = default;
  explicit Log(LogCallback callback);
  Log(const Log&) = delete;
  Log& operator=(const Log&) = delete;

  void warn(const std::string& source, const std::string& text);
  /// The warnings collected so far, in arrival order (empty with a callback).
  std::vector<LogMessage> messages() const;

 private:
  mutable std::mutex mutex_;  // guards messages_ and serialises callback_
  LogCallback callback_;
  std::vector<LogMessage> messages_;
};

/// Sets the process-wide callback for warnings of calls given no Log (an
/// empty callback drops them, the default). Thread-safe: calls of the
/// callback are serialised, and once set_log_callback returns the previous
/// callback is no longer running. The callback must not call
/// set_log_callback. Meant for a program's main (the CLI prints to stderr);
/// libraries and servers pass a Log instead.
void set_log_callback(LogCallback callback);

}  // namespace clrender
