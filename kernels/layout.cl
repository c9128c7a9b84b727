/* Reports the device's layout of the shared structs, so a test can compare
 * it with the host's (shared_types.h): out[0] is the size, then the offset
 * of every field in the order of CLR_RENDER_PARAMS_FIELDS. */
#include "shared_types.h"

#define CLR_OFFSET(type, field) ((int)((size_t) & (((type*)0)->field)))

__kernel void render_params_layout(__global int* out) {
  int i = 0;
  out[i++] = (int)sizeof(RenderParams);
#define CLR_REPORT_OFFSET(type, name) out[i++] = CLR_OFFSET(RenderParams, name);
  CLR_RENDER_PARAMS_FIELDS(CLR_REPORT_OFFSET)
#undef CLR_REPORT_OFFSET
}
