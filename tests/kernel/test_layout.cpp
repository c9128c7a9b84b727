// The parameter block must have the same layout on the host and the device.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <iterator>
#include <string>
#include <vector>

#include "cl/device_impl.hpp"
#include "cl/kernel_args.hpp"
#include "device_fixture.hpp"
#include "render/kernel_params.hpp"

using namespace clrender;

// Every field of CLR_RENDER_PARAMS_FIELDS, in its order.
struct Field {
  const char* name;
  std::size_t offset;
};
#define CLR_HOST_OFFSET(type, name) Field{#name, offsetof(detail::RenderParams, name)},
const Field kFields[] = {CLR_RENDER_PARAMS_FIELDS(CLR_HOST_OFFSET)};
#undef CLR_HOST_OFFSET

TEST(KernelLayout, RenderParamsMatchesTheHost) {
  auto& dev = test::shared_device().impl();
  const cl::Program& program = dev.programs.get("layout.cl", "");
  cl::Kernel kernel(program, "render_params_layout");
  const std::size_t count = 1 + std::size(kFields);
  cl::Buffer out(dev.context, CL_MEM_WRITE_ONLY, count * sizeof(cl_int));
  kernel.setArg(0, out);
  dev.queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(1));
  std::vector<cl_int> v(count);
  dev.queue.enqueueReadBuffer(out, CL_TRUE, 0, v.size() * sizeof(cl_int), v.data());
  EXPECT_EQ(v[0], int(sizeof(detail::RenderParams)));
  EXPECT_GE(std::size(kFields), 23u);  // the list as of this test
  for (std::size_t i = 0; i < std::size(kFields); ++i) {
    EXPECT_EQ(v[i + 1], int(kFields[i].offset)) << kFields[i].name;
  }
}

// The ray-march kernel's arguments are bound by name: every name the host
// sets exists in the signature, and a name that does not is refused.
TEST(KernelArgs, RaymarchArgumentsBindByName) {
  auto& dev = test::shared_device().impl();
  const cl::Program& program =
      dev.programs.get("raymarch.cl", "-DCLR_FIELD=0 -DCLR_VOXEL_T=float -DCLR_VOXEL_KIND=3");
  cl::Kernel kernel(program, "raymarch");
  detail::KernelArgs args(kernel);
  const std::vector<std::string> expected = {
      "params", "volume", "tf",   "table", "iso",    "iso_count", "lights",
      "skip",   "cell_range", "clip", "image", "values", "depths",   "sample_counts", "carry"};
  EXPECT_EQ(args.names(), expected);
  EXPECT_THROW(args.set("no_such_argument", cl_int(0)), Error);
  args.set("iso_count", cl_int(0));
  try {
    args.check_complete();
    FAIL() << "expected Error for the unset arguments";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("params"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("iso_count"), std::string::npos) << e.what();
  }
}

TEST(KernelBuild, FailureCarriesProgramOptionsAndLog) {
  auto& dev = test::shared_device().impl();
  try {
    dev.programs.get("raymarch.cl", "-DCLR_FIELD=0 -DCLR_VOXEL_T=no_such_type");
    FAIL() << "expected BuildError";
  } catch (const BuildError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("raymarch.cl"), std::string::npos) << m;
    EXPECT_NE(m.find("no_such_type"), std::string::npos) << m;
    EXPECT_NE(m.find("CL_BUILD_PROGRAM_FAILURE"), std::string::npos) << m;
    // The log names the real file, thanks to #line.
    EXPECT_NE(m.find("sampling.clh"), std::string::npos) << m;
  }
}
