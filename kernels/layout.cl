/* Reports the device's layout of the shared structs, so a test can compare
 * it with the host's (shared_types.h, tests/kernel/test_layout.cpp). */
#include "shared_types.h"

#define CLR_OFFSET(type, field) ((int)((size_t) & (((type*)0)->field)))

/* out[0] is the size, then the offset of every field in the order of
 * CLR_RENDER_PARAMS_FIELDS. */
__kernel void render_params_layout(__global int* out) {
  int i = 0;
  out[i++] = (int)sizeof(RenderParams);
#define CLR_REPORT_OFFSET(type, name) out[i++] = CLR_OFFSET(RenderParams, name);
  CLR_RENDER_PARAMS_FIELDS(CLR_REPORT_OFFSET)
#undef CLR_REPORT_OFFSET
}

/* out[0] is a pixel's floats, out[1] the slots, then per slot of
 * CLR_RAY_STATE_FIELDS, in its order: its index, kind and the bits of the
 * float a fresh ray holds there. */
__kernel void ray_state_layout(__global int* out) {
  int i = 0;
  out[i++] = CLR_RAY_FLOATS;
  out[i++] = CLR_RAY_SLOTS;
#define CLR_REPORT_SLOT(slot, member, kind, fresh) \
  out[i++] = CLR_RAY_##slot;                       \
  out[i++] = CLR_RAY_KIND_##kind;                  \
  out[i++] = CLR_RAY_KIND_##kind == CLR_RAY_KIND_BITS ? (int)(fresh) : as_int((float)(fresh));
  CLR_RAY_STATE_FIELDS(CLR_REPORT_SLOT)
#undef CLR_REPORT_SLOT
}
