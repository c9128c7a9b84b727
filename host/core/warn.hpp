#pragma once
// How library code warns: into `log` when the caller gave one, else to the
// process-wide callback (include/clrender/log.hpp). Never std::cerr.
#include <clrender/log.hpp>
#include <string>

namespace clrender::detail {

void warn(Log* log, const std::string& source, const std::string& text);

}  // namespace clrender::detail
