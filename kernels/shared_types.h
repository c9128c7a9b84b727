/* Plain structs and constants seen by both the host (C++) and the device
 * (OpenCL C). Only scalars and 16-byte vectors: never float3, which is 16
 * bytes on the device and 12 in GLM. The host static_asserts the layout in
 * host/render/kernel_params.hpp and a kernel test compares it on the device. */
#ifndef CLRENDER_SHARED_TYPES_H
#define CLRENDER_SHARED_TYPES_H

#ifdef __OPENCL_C_VERSION__
#define CLR_FLOAT4 float4
#define CLR_INT4 int4
#define CLR_INT int
#define CLR_FLOAT float
#else
#include <cmath>
#include <cstdint>
namespace clrender::detail {
struct alignas(16) Float4 {
  float x, y, z, w;
};
struct alignas(16) Int4 {
  std::int32_t x, y, z, w;
};
#define CLR_FLOAT4 Float4
#define CLR_INT4 Int4
#define CLR_INT std::int32_t
#define CLR_FLOAT float
#endif

#ifdef __OPENCL_C_VERSION__
/* Helpers are always inlined: PoCL otherwise may keep calls and spill. */
#define CLR_INLINE inline __attribute__((always_inline))
#endif

/* Values of the CLR_VOXEL_KIND build option (grid storage; CLR_VOXEL_T is the type). */
#define CLR_VOXEL_U8 0
#define CLR_VOXEL_S16 1
#define CLR_VOXEL_U16 2
#define CLR_VOXEL_F32 3

/* Values of the CLR_FIELD build option: where samples come from. */
#define CLR_FIELD_GRID 0
#define CLR_FIELD_COULOMB 1
#define CLR_FIELD_MARSCHNER_LOBB 2
#define CLR_FIELD_HYDROGEN 3
#define CLR_FIELD_SPHERE 4
#define CLR_FIELD_RAMP 5

#define CLR_SHADING_NONE 0
#define CLR_SHADING_PHONG 1
#define CLR_SHADING_TRANSMISSIVE 2
#define CLR_SHADING_TRANSMISSIVE_DIFFUSE 3

#define CLR_SILHOUETTE_OFF 0
#define CLR_SILHOUETTE_EXACT 1
#define CLR_SILHOUETTE_APPROX 2

/* Largest silhouette factor g (clrender::kMaxSilhouetteFactor). */
#define CLR_MAX_SILHOUETTE_FACTOR 64.0f

/* Values of the CLR_BLEND build option: how a ray's samples become a pixel
 * (raymarch.cl; clrender::Blend). */
#define CLR_BLEND_COMPOSITE 0
#define CLR_BLEND_MAX 1
#define CLR_BLEND_MIN 2
#define CLR_BLEND_AVERAGE 3

#define CLR_PROJECTION_PERSPECTIVE 0
#define CLR_PROJECTION_ORTHOGRAPHIC 1

/* Per-launch parameters of the ray-march kernel. World-space camera frame
 * (see clrender::RayFrame), the volume's placement, the transfer-function
 * domain and the sampling. The fields are listed once, here, as
 * X(type, name); the struct below, the device's layout report
 * (layout.cl) and the host's check of every field against it
 * (tests/kernel/test_layout.cpp) are all made from this list. */
#define CLR_RENDER_PARAMS_FIELDS(X)                                              \
  X(CLR_FLOAT4, eye)         /* world */                                        \
  X(CLR_FLOAT4, forward)     /* world, unit */                                  \
  X(CLR_FLOAT4, right)       /* world, carries the image half-width */          \
  X(CLR_FLOAT4, up)          /* world, carries the image half-height */         \
  X(CLR_FLOAT4, origin)      /* world position of voxel (0,0,0) */              \
  X(CLR_FLOAT4, inv_spacing) /* voxels per world unit, per axis */              \
  X(CLR_FLOAT4, field_lo)    /* procedural fields: native coordinates of voxel 0 */ \
  X(CLR_FLOAT4, field_step)  /* procedural fields: native units per voxel */    \
  X(CLR_INT4, dims)          /* voxels per axis */                              \
  X(CLR_FLOAT, value_lo)     /* transfer-function domain start, data units */   \
  X(CLR_FLOAT, value_scale)  /* 1 / (domain end - domain start) */              \
  X(CLR_FLOAT, step_world)   /* sampling distance d, world units */             \
  X(CLR_FLOAT, termination_opacity)                                             \
  X(CLR_INT, width)                                                             \
  X(CLR_INT, height)                                                            \
  X(CLR_INT, projection)                                                        \
  X(CLR_INT, tf_size)        /* entries of the 1D transfer-function table */    \
  X(CLR_INT, table_size)     /* n of the n x n pre-integration table(s) */      \
  X(CLR_INT, table_depth)    /* slices of the standard 3D table (length 0 .. d) */ \
  X(CLR_INT, light_count)    /* lights in the light buffer (shading) */         \
  X(CLR_FLOAT, ambient)      /* ambient intensity I_amb */                      \
  X(CLR_FLOAT4, specular)    /* rgb: specular colour C_spec, w: exponent p */   \
  X(CLR_INT4, macro_dims)    /* empty-space skipping: macro-cells per axis (xyz) \
                                and voxels per axis of a cell (w) */           \
  X(CLR_INT, clip_count)     /* half-spaces in the clip buffer (planes, crop) */ \
  X(CLR_FLOAT, depth_threshold) /* the depth output's opacity threshold */      \
  /* Bricks (CLR_BRICKED): this pass's brick holds voxels brick_origin ..     \
   * brick_origin + brick_dims - 1 (its own and a ghost layer) and owns the    \
   * segments that start in [own_lo, own_hi) (voxel index space, infinite on  \
   * the volume's outer faces). */                                            \
  X(CLR_INT4, brick_origin)                                                     \
  X(CLR_INT4, brick_dims)                                                       \
  X(CLR_FLOAT4, own_lo)                                                         \
  X(CLR_FLOAT4, own_hi)

#define CLR_DECLARE_FIELD(type, name) type name;
typedef struct {
  CLR_RENDER_PARAMS_FIELDS(CLR_DECLARE_FIELD)
} RenderParams;
#undef CLR_DECLARE_FIELD

/* The state of a ray between brick passes, per pixel: what the ray-march
 * kernel carries in its `carry` buffer (CLR_BRICKED) and the host holds as
 * clrender::RayStates, which sort-last rendering hands from renderer to
 * renderer. Listed once, here, as X(slot, member, kind, fresh): CLR_RAY_<slot>
 * is the slot's index among a pixel's floats; `member` what the kernel keeps
 * there (a field of its March state; for an output, the kernel's name of
 * the pixel's output); `fresh` its value for a ray that has met nothing
 * (a miss, if nothing follows); `kind` one of
 *   KEPT  a float the march carries and the image keeps (colour, opacity),
 *   OUT   an output the kernel writes for the image and never reads back,
 *   OWN   a float the march carries for itself,
 *   BITS  an int the march carries for itself, as the float of its bits.
 * The slots the image keeps (KEPT, OUT) come first, so that a pixel's first
 * floats are the image so far. The kernel's start, load and store of the
 * state (raymarch.cl), fresh_ray_states and RayStates' constants
 * (host/render/sort_last.cpp checks them), the carry buffer's size
 * (host/render/renderer.cpp), the device's layout report (layout.cl) and
 * its test (tests/kernel/test_layout.cpp) are all made from this list. */
#define CLR_RAY_STATE_FIELDS(X)                                                 \
  X(RED, acc.rgb.x, KEPT, 0.0f) /* colour so far, premultiplied */             \
  X(GREEN, acc.rgb.y, KEPT, 0.0f)                                               \
  X(BLUE, acc.rgb.z, KEPT, 0.0f)                                                \
  X(OPACITY, acc.a, KEPT, 0.0f)                                                 \
  X(DEPTH, pixel_depth, OUT, INFINITY) /* camera-space depth, +inf for none */ \
  X(VALUE, pixel_value, OUT, NAN)      /* the blend value, data units; NaN: a miss */ \
  /* The contribution that took the opacity across the depth threshold. */     \
  X(CROSSING_X0, crossing.x0, OWN, 0.0f)                                        \
  X(CROSSING_X1, crossing.x1, OWN, 0.0f)                                        \
  X(CROSSING_A0, crossing.a0, OWN, 0.0f)                                        \
  X(CROSSING_A1, crossing.a1, OWN, 0.0f)                                        \
  X(MARCH_VALUE, value, OWN, 0.0f)     /* the blend value so far, normalised */ \
  X(MARCH_DEPTH, depth, OWN, INFINITY) /* distance along the ray of the depth */ \
  X(COUNT, count, BITS, 0)             /* samples taken */

#define CLR_RAY_KIND_KEPT 0
#define CLR_RAY_KIND_OUT 1
#define CLR_RAY_KIND_OWN 2
#define CLR_RAY_KIND_BITS 3

/* CLR_RAY_<slot>, CLR_RAY_SLOTS (how many) and CLR_RAY_FLOATS, a pixel's
 * floats: the slots rounded up to a power of two, at least four (whole
 * float4s, and a pattern clEnqueueFillBuffer takes: at most 128 bytes). */
#define CLR_RAY_SLOT(slot, member, kind, fresh) CLR_RAY_##slot,
enum { CLR_RAY_STATE_FIELDS(CLR_RAY_SLOT) CLR_RAY_SLOTS };
#undef CLR_RAY_SLOT
enum {
  CLR_RAY_FLOATS = CLR_RAY_SLOTS <= 4    ? 4
                   : CLR_RAY_SLOTS <= 8  ? 8
                   : CLR_RAY_SLOTS <= 16 ? 16
                                         : 32
};

#ifndef __OPENCL_C_VERSION__
}  // namespace clrender::detail
#endif

#endif
