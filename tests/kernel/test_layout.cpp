// The parameter block must have the same layout on the host and the device.
#include <gtest/gtest.h>

#include <clrender/error.hpp>

#include "cl/device_impl.hpp"
#include "device_fixture.hpp"
#include "render/kernel_params.hpp"

using namespace clrender;

TEST(KernelLayout, RenderParamsMatchesTheHost) {
  auto& dev = test::shared_device().impl();
  const cl::Program& program = dev.programs.get("layout.cl", "");
  cl::Kernel kernel(program, "render_params_layout");
  cl::Buffer out(dev.context, CL_MEM_WRITE_ONLY, 12 * sizeof(cl_int));
  kernel.setArg(0, out);
  dev.queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(1));
  std::vector<cl_int> v(12);
  dev.queue.enqueueReadBuffer(out, CL_TRUE, 0, v.size() * sizeof(cl_int), v.data());
  using detail::RenderParams;
  EXPECT_EQ(v[0], int(sizeof(RenderParams)));
  EXPECT_EQ(v[1], int(offsetof(RenderParams, eye)));
  EXPECT_EQ(v[2], int(offsetof(RenderParams, dims)));
  EXPECT_EQ(v[3], int(offsetof(RenderParams, value_lo)));
  EXPECT_EQ(v[4], int(offsetof(RenderParams, termination_opacity)));
  EXPECT_EQ(v[5], int(offsetof(RenderParams, width)));
  EXPECT_EQ(v[6], int(offsetof(RenderParams, tf_size)));
  EXPECT_EQ(v[7], int(offsetof(RenderParams, table_size)));
  EXPECT_EQ(v[8], int(offsetof(RenderParams, table_depth)));
  EXPECT_EQ(v[9], int(offsetof(RenderParams, light_count)));
  EXPECT_EQ(v[10], int(offsetof(RenderParams, specular)));
  EXPECT_EQ(v[11], int(offsetof(RenderParams, macro_dims)));
}

TEST(KernelBuild, FailureCarriesProgramOptionsAndLog) {
  auto& dev = test::shared_device().impl();
  try {
    dev.programs.get("raymarch.cl", "-DFIELD=0 -DVOXEL_T=no_such_type");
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
