#include "render/preintegration.hpp"

#include <algorithm>
#include <clrender/error.hpp>
#include <cmath>

#include "cl/buffers.hpp"
#include "cl/device_limits.hpp"
#include "render/kernel_params.hpp"

namespace clrender::detail {
namespace {

// c(x) tau(x) and tau(x) at one position.
glm::dvec4 integrand(const TransferFunction& tf, double x) {
  const double tau = tf.attenuation(x);
  const glm::dvec3 c = tf.color(x);
  return {c * tau, tau};
}

// Exact integral of (c tau, tau) over [a, b] when [a, b] holds no control
// point inside: c and tau are linear there, c tau quadratic, and Simpson's
// rule is exact.
glm::dvec4 integrate_piece(const TransferFunction& tf, double a, double b) {
  return (b - a) / 6.0 * (integrand(tf, a) + 4.0 * integrand(tf, 0.5 * (a + b)) + integrand(tf, b));
}

std::vector<double> breakpoints(const TransferFunction& tf) {
  std::vector<double> x;
  for (const auto& p : tf.color_points()) x.push_back(p.x);
  for (const auto& p : tf.attenuation_points()) x.push_back(p.x);
  std::sort(x.begin(), x.end());
  x.erase(std::unique(x.begin(), x.end()), x.end());
  return x;
}

// Integral of (c tau, tau) over [a, b], split at the control points.
glm::dvec4 integrate(const TransferFunction& tf, const std::vector<double>& breaks, double a,
                     double b) {
  glm::dvec4 sum(0.0);
  double lo = a;
  auto it = std::upper_bound(breaks.begin(), breaks.end(), a);
  for (; it != breaks.end() && *it < b; ++it) {
    sum += integrate_piece(tf, lo, *it);
    lo = *it;
  }
  return sum + integrate_piece(tf, lo, b);
}

}  // namespace

void composite_reference(glm::dvec4& acc, glm::dvec3 assoc, double alpha) {
  const double w = 1.0 - acc.a;
  acc.r += w * assoc.r;
  acc.g += w * assoc.g;
  acc.b += w * assoc.b;
  acc.a += w * alpha;
}

std::vector<Float4> prefix_steps(const TransferFunction& tf, double lo, double hi, int count) {
  const std::vector<double> breaks = breakpoints(tf);
  std::vector<Float4> steps(std::size_t(count - 1));
  for (int i = 0; i + 1 < count; ++i) {
    const glm::dvec4 d = integrate(tf, breaks, lo + (hi - lo) * i / (count - 1),
                                   lo + (hi - lo) * (i + 1) / (count - 1));
    steps[std::size_t(i)] = {float(d.r), float(d.g), float(d.b), float(d.a)};
  }
  return steps;
}

std::vector<Float4> prefix_sums(const TransferFunction& tf, int count) {
  const std::vector<double> breaks = breakpoints(tf);
  std::vector<Float4> sums(static_cast<std::size_t>(count));
  glm::dvec4 running(0.0);
  sums[0] = {0.0f, 0.0f, 0.0f, 0.0f};
  for (int i = 1; i < count; ++i) {
    running += integrate(tf, breaks, double(i - 1) / (count - 1), double(i) / (count - 1));
    sums[std::size_t(i)] = {float(running.r), float(running.g), float(running.b), float(running.a)};
  }
  return sums;
}

PreintegratedTable build_scale_invariant_table(DeviceImpl& dev, const TransferFunction& tf, int n) {
  const int substeps = kPreintegrationSubsteps;
  check_allocation(dev.info, si_table_entries(n) * sizeof(Float4), "pre-integration table");
  // Cells 0 .. n span [-h, 1 + h]: one cell beyond each end of the domain.
  const double h = 1.0 / (n - 1);
  const std::vector<Float4> steps = prefix_steps(tf, -h, 1.0 + h, (n + 1) * substeps + 1);
  cl::Context& ctx = dev.context;
  cl::Buffer steps_buf = make_buffer(ctx, steps.data(), steps.size() * sizeof(Float4),
                                     "clCreateBuffer (pre-integration steps)");
  PreintegratedTable t;
  cl::Event e1, e2;
  cl_call("pre-integration (scale-invariant)", [&] {
    cl::Buffer up(ctx, CL_MEM_READ_WRITE, std::size_t(n + 1) * sizeof(Float4));
    cl::Buffer down(ctx, CL_MEM_READ_WRITE, std::size_t(n + 1) * sizeof(Float4));
    t.buffer = cl::Buffer(ctx, CL_MEM_READ_WRITE, si_table_entries(n) * sizeof(Float4));
    const cl::Program& program = dev.programs.get("preintegrate.cl", "");
    cl::Kernel cells(program, "preintegrate_cells");
    cells.setArg(0, n);
    cells.setArg(1, substeps);
    cells.setArg(2, steps_buf);
    cells.setArg(3, up);
    cells.setArg(4, down);
    dev.queue.enqueueNDRangeKernel(cells, cl::NullRange, cl::NDRange(std::size_t(n + 1)),
                                   cl::NullRange, nullptr, &e1);
    cl::Kernel rows(program, "preintegrate_rows");
    rows.setArg(0, n);
    rows.setArg(1, up);
    rows.setArg(2, down);
    rows.setArg(3, t.buffer);
    dev.queue.enqueueNDRangeKernel(rows, cl::NullRange, cl::NDRange(std::size_t(n)), cl::NullRange,
                                   nullptr, &e2);
    return e2.wait();
  });
  t.kernel_ms = event_ms(e1) + event_ms(e2);
  return t;
}

PreintegratedTable build_standard_table(DeviceImpl& dev, const TransferFunction& tf, int n,
                                        int depth, double d_max) {
  const int substeps = kStandardSubsteps;
  const int fine = (n - 1) * kPreintegrationSubsteps + 1;
  check_allocation(dev.info, std::size_t(n) * n * depth * sizeof(Float4),
                   "standard 3D pre-integration table");
  const std::vector<Float4> sums = prefix_sums(tf, fine);
  const std::vector<Float4> tf1d = resample_transfer_function(tf, fine);
  cl::Context& ctx = dev.context;
  cl::Buffer sums_buf = make_buffer(ctx, sums.data(), sums.size() * sizeof(Float4),
                                    "clCreateBuffer (pre-integration sums)");
  cl::Buffer tf_buf = make_buffer(ctx, tf1d.data(), tf1d.size() * sizeof(Float4),
                                  "clCreateBuffer (transfer function)");
  PreintegratedTable t;
  cl::Event e;
  cl_call("pre-integration (standard)", [&] {
    t.buffer = cl::Buffer(ctx, CL_MEM_READ_WRITE, std::size_t(n) * n * depth * sizeof(Float4));
    cl::Kernel k(dev.programs.get("preintegrate.cl", ""), "preintegrate_standard");
    k.setArg(0, n);
    k.setArg(1, depth);
    k.setArg(2, float(d_max));
    k.setArg(3, substeps);
    k.setArg(4, fine);
    k.setArg(5, sums_buf);
    k.setArg(6, tf_buf);
    k.setArg(7, fine);
    k.setArg(8, t.buffer);
    dev.queue.enqueueNDRangeKernel(k, cl::NullRange,
                                   cl::NDRange(std::size_t(n), std::size_t(n), std::size_t(depth)),
                                   cl::NullRange, nullptr, &e);
    return e.wait();
  });
  t.kernel_ms = event_ms(e);
  return t;
}

std::vector<Float4> read_table(DeviceImpl& dev, const cl::Buffer& buffer, std::size_t entries) {
  std::vector<Float4> out(entries);
  cl_call("clEnqueueReadBuffer (table)", [&] {
    return dev.queue.enqueueReadBuffer(buffer, CL_TRUE, 0, entries * sizeof(Float4), out.data());
  });
  return out;
}

glm::dvec4 reference_scale_invariant_entry(const TransferFunction& tf, double s_f, double s_b,
                                           int steps) {
  // Walk from s_f to s_b with measure |ds|: each small step of length h
  // has opacity 1 - exp(-tau h) and colour c times that (midpoint rule).
  glm::dvec4 acc(0.0);
  const double h = (s_b - s_f) / steps;
  for (int i = 0; i < steps; ++i) {
    const double s = s_f + (i + 0.5) * h;
    const double alpha = 1.0 - std::exp(-tf.attenuation(s) * std::abs(h));
    composite_reference(acc, tf.color(s) * alpha, alpha);
  }
  return acc;
}

glm::dvec4 reference_standard_entry(const TransferFunction& tf, double s_f, double s_b, double d,
                                    int steps) {
  // Walk the physical length d with s linear in it (Engel et al. 2001).
  glm::dvec4 acc(0.0);
  const double h = d / steps;
  for (int i = 0; i < steps; ++i) {
    const double s = s_f + (s_b - s_f) * (i + 0.5) / steps;
    const double alpha = 1.0 - std::exp(-tf.attenuation(s) * h);
    composite_reference(acc, tf.color(s) * alpha, alpha);
  }
  return acc;
}

}  // namespace clrender::detail
