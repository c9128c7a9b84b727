/* Ray marching: one ray per work-item, front to back (math.md §1-5).
 *
 * Build options (host/render/kernel_params.cpp):
 *   FIELD                        CLR_FIELD_GRID or a procedural field id
 *   VOXEL_T                      uchar, short, ushort or float (grid only)
 *   INTEGRAL_SCALE_INVARIANT     1: data-space integral, 0: standard integral
 *   CLASSIFICATION_PREINTEGRATED 1: table lookups per segment, 0: per sample
 *   STANDARD_ALWAYS_3D           1: standard lookups always in the 3D table
 *                                (for comparisons), 0: 2D for full steps
 *
 * The ray is cut into segments of length d from where it enters the box;
 * the last one ends where the ray leaves it, so the lengths sum to the exact
 * path length. Post-classification samples each segment at its midpoint:
 *   standard:        alpha = 1 - exp(-tau_p(s) len)
 *   scale-invariant: alpha = 1 - exp(-tau_d(s) |grad s . u| len)  (K 8-11)
 * Pre-integrated classification samples the segment ends and looks up
 * (s_f, s_b): scale-invariant in the one 2D table that serves every length;
 * standard in the 3D table (s_f, s_b, len), whose last slice is len = d.
 * Isosurfaces (scale-invariant only) are delta peaks composited exactly at
 * each crossing, in traversal order. Values are normalised to the
 * transfer-function domain throughout. */

#ifndef INTEGRAL_SCALE_INVARIANT
#define INTEGRAL_SCALE_INVARIANT 1
#endif
#ifndef CLASSIFICATION_PREINTEGRATED
#define CLASSIFICATION_PREINTEGRATED 0
#endif
#ifndef STANDARD_ALWAYS_3D
#define STANDARD_ALWAYS_3D 0
#endif
/* Read by sampling.clh: only scale-invariant post-classification needs the
 * gradient (for the projected gradient). */
#define NEED_GRADIENT (INTEGRAL_SCALE_INVARIANT && !CLASSIFICATION_PREINTEGRATED)

#include "classify.clh"
#include "sampling.clh"
#include "shared_types.h"

/* Entry and exit distances of the ray o + x u with the box [0, dims - 1]
 * (index space; x is world length). Returns 0 when the ray misses. */
CLR_INLINE int clip_to_box(float3 o, float3 u, int4 dims, float* x_near, float* x_far) {
  float3 hi = convert_float3(dims.xyz - 1);
  /* Axis-parallel rays: a tiny direction keeps the slab test finite. */
  float3 safe_u = select(u, copysign((float3)(1e-30f), u), fabs(u) < 1e-30f);
  float3 inv = 1.0f / safe_u;
  float3 t0 = (0.0f - o) * inv, t1 = (hi - o) * inv;
  float3 lo3 = fmin(t0, t1), hi3 = fmax(t0, t1);
  *x_near = fmax(fmax(fmax(lo3.x, lo3.y), lo3.z), 0.0f);
  *x_far = fmin(fmin(hi3.x, hi3.y), hi3.z);
  return *x_far > *x_near;
}

/* Isosurfaces: iso[2i] = (normalised value, opacity, 0, 0), iso[2i + 1] =
 * (r, g, b, 0), sorted by value. */
#define ISO_ARGS __global const float4* restrict iso, const int iso_count

/* The continuous part of a span from -> to of one segment. */
CLR_INLINE void composite_span(float4* acc, __global const float4* restrict table, int n,
                               float from, float to) {
#if CLASSIFICATION_PREINTEGRATED && INTEGRAL_SCALE_INVARIANT
  const float4 c = table_lookup_sheared(table, n, from, to);
  composite(acc, c.xyz, c.w);
#endif
}

CLR_INLINE void composite_isosurface(float4* acc, ISO_ARGS, int i) {
  const float opacity = iso[2 * i].y;
  composite(acc, iso[2 * i + 1].xyz * opacity, opacity);
}

/* The segment s_f -> s_b, cut at every isosurface it crosses
 * (min < s_iso <= max, so a crossing at a sample counts once), in the order
 * crossed: span, isosurface, span, ..., span. */
CLR_INLINE void composite_segment(float4* acc, __global const float4* restrict table, int n,
                                  ISO_ARGS, float s_f, float s_b) {
  float from = s_f;
  if (s_b > s_f) {
    for (int i = 0; i < iso_count; ++i) {
      const float v = iso[2 * i].x;
      if (v > s_f && v <= s_b) {
        composite_span(acc, table, n, from, v);
        composite_isosurface(acc, iso, iso_count, i);
        from = v;
      }
    }
  } else if (s_b < s_f) {
    for (int i = iso_count - 1; i >= 0; --i) {
      const float v = iso[2 * i].x;
      if (v > s_b && v <= s_f) {
        composite_span(acc, table, n, from, v);
        composite_isosurface(acc, iso, iso_count, i);
        from = v;
      }
    }
  }
  composite_span(acc, table, n, from, s_b);
}

__kernel void raymarch(const RenderParams P, VOLUME_ARG, __global const float4* restrict tf,
                       __global const float4* restrict table, ISO_ARGS,
                       __global float4* restrict image, __global uint* restrict sample_counts) {
  const int px = get_global_id(0), py = get_global_id(1);
  if (px >= P.width || py >= P.height) return;
  const size_t pixel = (size_t)py * (size_t)P.width + (size_t)px;

  const float u = 2.0f * ((float)px + 0.5f) / (float)P.width - 1.0f;
  const float v = 1.0f - 2.0f * ((float)py + 0.5f) / (float)P.height;
  float3 o, dir;
  if (P.projection == CLR_PROJECTION_PERSPECTIVE) {
    o = P.eye.xyz;
    dir = normalize(P.forward.xyz + u * P.right.xyz + v * P.up.xyz);
  } else {
    o = P.eye.xyz + u * P.right.xyz + v * P.up.xyz;
    dir = P.forward.xyz;
  }
  /* The ray in voxel-index space, still parameterised by world length. */
  const float3 o_idx = (o - P.origin.xyz) * P.inv_spacing.xyz;
  const float3 u_idx = dir * P.inv_spacing.xyz;
  const int n = P.table_size;

  float4 acc = (float4)(0.0f);
  uint count = 0;
  float x_near, x_far;
  if (clip_to_box(o_idx, u_idx, P.dims, &x_near, &x_far)) {
    const float d = P.step_world;
    const int segments = (int)ceil((x_far - x_near) / d);
    float3 grad_idx;
#if CLASSIFICATION_PREINTEGRATED
    float s_prev = (sample_volume(VOLUME_PASS, &P, o_idx + x_near * u_idx, &grad_idx) -
                    P.value_lo) * P.value_scale;
    ++count;
    for (int i = 0; i < segments; ++i) {
      const float xa = x_near + (float)i * d;
      const float xb = fmin(xa + d, x_far);
      const float s = (sample_volume(VOLUME_PASS, &P, o_idx + xb * u_idx, &grad_idx) -
                       P.value_lo) * P.value_scale;
      ++count;
#if INTEGRAL_SCALE_INVARIANT
      composite_segment(&acc, table, n, iso, iso_count, s_prev, s);
#else
#if STANDARD_ALWAYS_3D
      const float4 c = table_lookup_3d(table, n, P.table_depth, s_prev, s,
                                       (xb - xa) / d * (float)(P.table_depth - 1));
#else
      /* Full steps read the 2D slice of length d; the exit's partial step
       * needs the third dimension. */
      const float4 c = xa + d <= x_far
                           ? table_lookup_2d(table + (size_t)(P.table_depth - 1) * n * n, n,
                                             s_prev, s)
                           : table_lookup_3d(table, n, P.table_depth, s_prev, s,
                                             (xb - xa) / d * (float)(P.table_depth - 1));
#endif
      composite(&acc, c.xyz, c.w);
#endif
      s_prev = s;
      if (acc.w >= P.termination_opacity) break;
    }
#else
    /* Post-classification; isosurfaces are composited between consecutive
     * samples, so the entry and exit values are sampled too when any exist. */
    float s_prev = 0.0f;
    if (iso_count > 0) {
      s_prev = (sample_volume(VOLUME_PASS, &P, o_idx + x_near * u_idx, &grad_idx) - P.value_lo) *
               P.value_scale;
      ++count;
    }
    for (int i = 0; i < segments; ++i) {
      const float xa = x_near + (float)i * d;
      const float len = fmin(xa + d, x_far) - xa;
      const float s_raw = sample_volume(VOLUME_PASS, &P, o_idx + (xa + 0.5f * len) * u_idx, &grad_idx);
      const float s = (s_raw - P.value_lo) * P.value_scale;
      ++count;
      if (iso_count > 0) {
        composite_segment(&acc, table, n, iso, iso_count, s_prev, s);
        s_prev = s;
      }
      const float4 c = tf_lookup(tf, P.tf_size, s);
#if INTEGRAL_SCALE_INVARIANT
      const float depth = c.w * fabs(dot(grad_idx, u_idx)) * P.value_scale * len;
#else
      const float depth = c.w * len;
#endif
      const float alpha = 1.0f - exp(-depth);
      composite(&acc, c.xyz * alpha, alpha);
      if (acc.w >= P.termination_opacity) break;
    }
    if (iso_count > 0 && acc.w < P.termination_opacity) {
      const float s = (sample_volume(VOLUME_PASS, &P, o_idx + x_far * u_idx, &grad_idx) -
                       P.value_lo) * P.value_scale;
      ++count;
      composite_segment(&acc, table, n, iso, iso_count, s_prev, s);
    }
#endif
  }
  image[pixel] = acc;
  sample_counts[pixel] = count;
}
