#include "cl/program_cache.hpp"

#include <clrender/error.hpp>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "cl/embedded_files.hpp"
#include "core/warn.hpp"

namespace clrender::detail {
namespace {

std::string read_kernel_file(const std::string& name) {
  if (const char* dir = std::getenv("CLRENDER_KERNEL_DIR"); dir && *dir) {
    const std::string path = std::string(dir) + "/" + name;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error("CLRENDER_KERNEL_DIR: cannot read kernel file " + path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  for (const EmbeddedFile& f : embedded_kernel_files()) {
    if (name == f.name) return std::string(f.data, f.size);
  }
  throw Error("kernel file '" + name + "' is not embedded in the library");
}

// Inlines #include "..." lines; #line directives keep the real file names
// and line numbers in build logs.
void flatten(const std::string& name, std::set<std::string>& seen, std::ostringstream& out) {
  if (!seen.insert(name).second) return;  // every file is include-guarded anyway
  const std::string id = "\"" + name + "\"";
  std::istringstream in(read_kernel_file(name));
  std::string line;
  int line_no = 0;
  out << "#line 1 " << id << "\n";
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line.compare(first, 8, "#include") == 0) {
      const auto q1 = line.find('"');
      const auto q2 = q1 == std::string::npos ? q1 : line.find('"', q1 + 1);
      if (q2 != std::string::npos) {
        flatten(line.substr(q1 + 1, q2 - q1 - 1), seen, out);
        out << "#line " << line_no + 1 << " " << id << "\n";
        continue;
      }
    }
    out << line << "\n";
  }
}

// A build log as log messages about `file`: a first line naming the build
// options, then one message per non-blank line of the log (a message is one
// line).
void warn_build_log(const std::string& file, const std::string& options, const std::string& log) {
  std::istringstream in(log);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  }
  detail::warn(nullptr, file,
               "build log with options '" + options + "': " +
                   (lines.empty() ? std::string("empty")
                                  : std::to_string(lines.size()) + " line" +
                                        (lines.size() > 1 ? "s" : "")));
  for (const std::string& line : lines) detail::warn(nullptr, file, "build log: " + line);
}

}  // namespace

std::string ProgramCache::flattened_source(const std::string& file) {
  std::set<std::string> seen;
  std::ostringstream out;
  flatten(file, seen, out);
  return out.str();
}

const cl::Program& ProgramCache::get(const std::string& file, const std::string& options) {
  const auto key = std::make_pair(file, options);
  const std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = programs_.find(key); it != programs_.end()) return it->second;

  const std::string source = flattened_source(file);
  cl::Program program =
      cl_call("clCreateProgramWithSource", [&] { return cl::Program(context_, source); });
  // Argument names for binding by name (cl/kernel_args.hpp).
  std::string full_options = "-cl-std=CL1.2 -cl-kernel-arg-info " + options;
  // For kernel experiments: extra options for every program.
  if (const char* extra = std::getenv("CLRENDER_CL_OPTIONS"))
    full_options += std::string(" ") + extra;
  try {
    program.build({device_}, full_options.c_str());
  } catch (const cl::Error& e) {
    std::string log;
    try {
      log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
    } catch (const cl::Error&) {
      log = "(no build log available)";
    }
    throw BuildError("clBuildProgram failed for " + file + " with options '" + full_options +
                         "': " + cl_error_name(e.err()) + "\n" + log,
                     e.err());
  }
  // For kernel work: the compiler's warnings of every successful build, to
  // the process-wide log callback (the CLI prints them on stderr).
  if (const char* show = std::getenv("CLRENDER_BUILD_LOG"); show && *show) {
    warn_build_log(file, full_options, program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_));
  }
  return programs_.emplace(key, std::move(program)).first->second;
}

}  // namespace clrender::detail
