#include <clrender/log.hpp>
#include <utility>

#include "core/warn.hpp"

namespace clrender {
namespace {

// The process-wide default is the one global here, kept because a program's
// warnings belong to the program: the CLI (and a user's main) sets one
// callback instead of threading a Log through every call that might warn,
// while library users who want no shared state pass a Log in ReadOptions,
// which always wins. The mutex makes set_log_callback and warnings on other
// threads safe, and serialises the callback so lines never interleave.
struct DefaultSink {
  std::mutex mutex;
  LogCallback callback;
};

DefaultSink& default_sink() {
  static DefaultSink sink;
  return sink;
}

}  // namespace

std::string to_string(const LogMessage& message) {
  return message.source + ": warning: " + message.text;
}

Log::Log(LogCallback callback) : callback_(std::move(callback)) {}

void Log::warn(const std::string& source, const std::string& text) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (callback_) {
    callback_(LogMessage{source, text});
  } else {
    messages_.push_back(LogMessage{source, text});
  }
}

std::vector<LogMessage> Log::messages() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return messages_;
}

void set_log_callback(LogCallback callback) {
  DefaultSink& sink = default_sink();
  const std::lock_guard<std::mutex> lock(sink.mutex);
  sink.callback = std::move(callback);
}

namespace detail {
void warn(Log* log, const std::string& source, const std::string& text) {
  if (log) {
    log->warn(source, text);
    return;
  }
  DefaultSink& sink = default_sink();
  const std::lock_guard<std::mutex> lock(sink.mutex);
  if (sink.callback) sink.callback(LogMessage{source, text});
}
}  // namespace detail

}  // namespace clrender
