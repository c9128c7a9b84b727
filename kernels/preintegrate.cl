/* Pre-integration tables (docs/theory.md §4), built in O(n^2) without the unstable
 * exp(+T) closed form: only opacities in [0, 1] and their complements are
 * ever multiplied.
 *
 * The scale-invariant table has n rows f (s_f = f h, h = 1 / (n - 1)) and
 * n + 2 columns b = -1 .. n (s_b = b h; the first and last lie one cell
 * outside the domain, where the transfer function holds its end values, so
 * that the sheared lookup's corners always exist). Entry (f, b), at index
 * f * (n + 2) + b + 1, is the premultiplied (r, g, b, alpha) of the segment
 * s_f -> s_b. The standard tables hold the same, indexed (k * n + f) * n + b.
 *
 * Inputs are exact sub-step integrals of the transfer function from the host
 * (host/render/preintegration.cpp): for sub-step i of the normalised domain,
 * steps[i] = (int c tau, int tau) over it, in double then rounded once. */

#ifdef CLR_LANES
#error "the table builders are single-lane code"
#endif
#include "options.clh"
#include "classify.clh"
#include "shared_types.h"

/* One sub-step as a segment: opacity 1 - exp(-dT) is exact; its colour is
 * the tau-weighted mean colour dK / dT times that opacity. */
CLR_INLINE void composite_step(rgba* acc, float4 step) {
  const float dt = step.w;
  const float alpha = 1.0f - exp(-dt);
  /* alpha / dT, stable as dT -> 0. */
  const float ratio = dt > 1e-4f ? alpha / dt : 1.0f - 0.5f * dt;
  composite(acc, v3_make(step.x * ratio, step.y * ratio, step.z * ratio), alpha);
}

/* Composites a table entry (associated colour, opacity) behind acc. */
CLR_INLINE void composite_entry(rgba* acc, float4 e) {
  composite(acc, v3_make(e.x, e.y, e.z), e.w);
}

/* Cells: up[k] is the segment s_{k-1} -> s_k, down[k] is s_k -> s_{k-1}
 * (k = 0 .. n), each composited from its `substeps` sub-steps in traversal
 * order. */
__kernel void preintegrate_cells(const int n, const int substeps,
                                 __global const float4* restrict steps,
                                 __global float4* restrict up, __global float4* restrict down) {
  const int k = get_global_id(0);
  if (k > n) return;
  __global const float4* s = steps + (size_t)k * (size_t)substeps;
  rgba acc_up = CLR_RGBA_ZERO, acc_down = CLR_RGBA_ZERO;
  for (int j = 0; j < substeps; ++j) composite_step(&acc_up, s[j]);
  for (int j = substeps - 1; j >= 0; --j) composite_step(&acc_down, s[j]);
  up[k] = rgba_lane(acc_up, 0);
  down[k] = rgba_lane(acc_down, 0);
}

/* Rows: entry (f, b + 1) is entry (f, b) with cell b + 1 = [s_b, s_{b+1}]
 * composited behind it; the mirror rule for b < f. Colour is asymmetric
 * (traversal order), opacity symmetric, and (s, s) is transparent black. */
__kernel void preintegrate_rows(const int n, __global const float4* restrict up,
                                __global const float4* restrict down,
                                __global float4* restrict table) {
  const int f = get_global_id(0);
  if (f >= n) return;
  __global float4* row = table + (size_t)f * (size_t)(n + 2) + 1; /* row[b], b = -1 .. n */
  row[f] = (float4)(0.0f);
  rgba acc = CLR_RGBA_ZERO;
  for (int b = f + 1; b <= n; ++b) {
    composite_entry(&acc, up[b]);
    row[b] = rgba_lane(acc, 0);
  }
  rgba back = CLR_RGBA_ZERO;
  for (int b = f - 1; b >= -1; --b) {
    composite_entry(&back, down[b + 1]);
    row[b] = rgba_lane(back, 0);
  }
}

/* Standard pre-integration (Engel et al. 2001) for physical length
 * d_k = d_max k / (depth - 1): with s linear from s_f to s_b over d, a
 * sub-step of data extent ds has optical depth (d / |s_b - s_f|) dT. The
 * colour of a sub-step is dK / dT from the prefix sums K, T (prefix[i] at
 * s = i / (count - 1), interpolated). Slice k = depth - 1 is the 2D table of
 * the fixed step d_max. Index: (k * n + f) * n + b. */
__kernel void preintegrate_standard(const int n, const int depth, const float d_max,
                                    const int substeps, const int prefix_count,
                                    __global const float4* restrict prefix,
                                    __global const float4* restrict tf, const int tf_size,
                                    __global float4* restrict table) {
  const int b = get_global_id(0), f = get_global_id(1), k = get_global_id(2);
  if (b >= n || f >= n || k >= depth) return;
  const float d = depth > 1 ? d_max * (float)k / (float)(depth - 1) : d_max;
  const float s_f = (float)f / (float)(n - 1), s_b = (float)b / (float)(n - 1);
  rgba acc = CLR_RGBA_ZERO;
  if (f == b) {
    const rgba c = tf_lookup(tf, tf_size, s_f);
    const float alpha = 1.0f - exp(-c.a * d);
    acc.rgb = v3_scale(c.rgb, alpha);
    acc.a = alpha;
  } else if (d > 0.0f) {
    const float ratio = d / fabs(s_b - s_f);
    const float sign = s_b > s_f ? 1.0f : -1.0f;
    float4 prev = (float4)(0.0f);
    for (int j = 0; j <= substeps; ++j) {
      const float s = s_f + (s_b - s_f) * (float)j / (float)substeps;
      const float x = clamp(s, 0.0f, 1.0f) * (float)(prefix_count - 1);
      const int i = min((int)x, prefix_count - 2);
      const float4 p = mix(prefix[i], prefix[i + 1], x - (float)i);
      if (j > 0) composite_step(&acc, sign * ratio * (p - prev));
      prev = p;
    }
  }
  table[((size_t)k * (size_t)n + (size_t)f) * (size_t)n + (size_t)b] = rgba_lane(acc, 0);
}
