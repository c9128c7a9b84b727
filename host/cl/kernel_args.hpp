#pragma once
// Kernel arguments bound by the names in the kernel's own signature
// (clGetKernelArgInfo; programs are built with -cl-kernel-arg-info), so the
// order lives in the .cl file alone and a new argument renumbers nothing.
#include <string>
#include <vector>

#include "cl/cl_bindings.hpp"

namespace clrender::detail {

class KernelArgs {
 public:
  /// Reads the argument names of `kernel` (which must outlive this).
  explicit KernelArgs(cl::Kernel& kernel);

  /// Sets argument `name`: a cl::Buffer, or a plain value (scalar or struct
  /// of the kernel's type) passed by value. Throws Error for a name the
  /// kernel does not have.
  template <typename T>
  KernelArgs& set(const std::string& name, const T& value) {
    const unsigned i = index(name);
    cl_call("clSetKernelArg", [&] { return kernel_.setArg(i, value); });
    set_[i] = true;
    return *this;
  }

  /// Throws Error naming every argument not set yet.
  void check_complete() const;

  const std::vector<std::string>& names() const { return names_; }

 private:
  unsigned index(const std::string& name) const;

  cl::Kernel& kernel_;
  std::string kernel_name_;
  std::vector<std::string> names_;
  std::vector<bool> set_;
};

}  // namespace clrender::detail
