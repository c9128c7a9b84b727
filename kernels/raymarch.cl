/* Ray marching: one ray per work-item, front to back (math.md §1-4).
 *
 * Build options (host/render/renderer.cpp):
 *   FIELD                    CLR_FIELD_GRID or a procedural field id
 *   VOXEL_T                  uchar, short, ushort or float (grid only)
 *   INTEGRAL_SCALE_INVARIANT 1: data-space integral, 0: standard integral
 *
 * The ray is cut into segments of length d from where it enters the box;
 * the last segment ends where the ray leaves it, so the segment lengths sum
 * to the exact path length. Post-classification samples each segment at its
 * midpoint:
 *   standard:        alpha = 1 - exp(-tau_p(s) len)
 *   scale-invariant: alpha = 1 - exp(-tau_d(s) |grad s . u| len)  (K 8-11)
 * with s normalised to the transfer-function domain. */

#ifndef INTEGRAL_SCALE_INVARIANT
#define INTEGRAL_SCALE_INVARIANT 1
#endif
/* Read by sampling.clh: the standard integral needs no gradient. */
#define NEED_GRADIENT INTEGRAL_SCALE_INVARIANT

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

__kernel void raymarch(const RenderParams P, VOLUME_ARG, __global const float4* restrict tf,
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

  float4 acc = (float4)(0.0f);
  uint count = 0;
  float x_near, x_far;
  if (clip_to_box(o_idx, u_idx, P.dims, &x_near, &x_far)) {
    const float d = P.step_world;
    const int segments = (int)ceil((x_far - x_near) / d);
    for (int i = 0; i < segments; ++i) {
      const float xa = x_near + (float)i * d;
      const float len = fmin(xa + d, x_far) - xa;
      float3 grad_idx;
      const float s = sample_volume(VOLUME_PASS, &P, o_idx + (xa + 0.5f * len) * u_idx, &grad_idx);
      ++count;
      const float4 c = tf_lookup(tf, P.tf_size, (s - P.value_lo) * P.value_scale);
#if INTEGRAL_SCALE_INVARIANT
      const float depth = c.w * fabs(dot(grad_idx, u_idx)) * P.value_scale * len;
#else
      const float depth = c.w * len;
#endif
      const float alpha = 1.0f - exp(-depth);
      composite(&acc, c.xyz * alpha, alpha);
      if (acc.w >= P.termination_opacity) break;
    }
  }
  image[pixel] = acc;
  sample_counts[pixel] = count;
}
