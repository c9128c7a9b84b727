#include "cl/kernel_args.hpp"

#include <clrender/error.hpp>

namespace clrender::detail {

KernelArgs::KernelArgs(cl::Kernel& kernel) : kernel_(kernel) {
  kernel_name_ =
      cl_call("clGetKernelInfo", [&] { return kernel.getInfo<CL_KERNEL_FUNCTION_NAME>(); });
  // Some platforms count the terminating NUL in the name.
  while (!kernel_name_.empty() && kernel_name_.back() == '\0') kernel_name_.pop_back();
  const cl_uint count =
      cl_call("clGetKernelInfo", [&] { return kernel.getInfo<CL_KERNEL_NUM_ARGS>(); });
  for (cl_uint i = 0; i < count; ++i) {
    std::string name =
        cl_call("clGetKernelArgInfo", [&] { return kernel.getArgInfo<CL_KERNEL_ARG_NAME>(i); });
    while (!name.empty() && name.back() == '\0') name.pop_back();
    names_.push_back(std::move(name));
  }
  set_.assign(names_.size(), false);
}

unsigned KernelArgs::index(const std::string& name) const {
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == name) return unsigned(i);
  }
  throw Error("kernel " + kernel_name_ + " has no argument '" + name + "'");
}

void KernelArgs::check_complete() const {
  std::string missing;
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (!set_[i]) missing += (missing.empty() ? "" : ", ") + names_[i];
  }
  if (!missing.empty()) throw Error("kernel " + kernel_name_ + ": arguments not set: " + missing);
}

}  // namespace clrender::detail
