#pragma once
/// \file error.hpp
/// The one public error hierarchy. Every failure the library reports is a
/// clrender::Error; the subclasses say whose fault it was.

#include <stdexcept>
#include <string>

namespace clrender {

/// Base of every error clrender throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input: a file, field or value that cannot be used. The message names
/// the file (or flag), the field and what is wrong, on one line.
class InputError : public Error {
 public:
  using Error::Error;
};

/// An OpenCL call failed. The message names the API call, the symbolic CL_*
/// code and a hint.
class DeviceError : public Error {
 public:
  DeviceError(const std::string& message, int cl_code) : Error(message), cl_code_(cl_code) {}
  int cl_code() const { return cl_code_; }

 private:
  int cl_code_;
};

/// A kernel program failed to build; the message carries the program name,
/// its build options and the build log.
class BuildError : public DeviceError {
 public:
  using DeviceError::DeviceError;
};

}  // namespace clrender
