/* Reports the device's layout of the shared structs, so a test can compare
 * it with the host's (shared_types.h). */
#include "shared_types.h"

#define CLR_OFFSET(type, field) ((int)((size_t) & (((type*)0)->field)))

__kernel void render_params_layout(__global int* out) {
  out[0] = (int)sizeof(RenderParams);
  out[1] = CLR_OFFSET(RenderParams, eye);
  out[2] = CLR_OFFSET(RenderParams, dims);
  out[3] = CLR_OFFSET(RenderParams, value_lo);
  out[4] = CLR_OFFSET(RenderParams, termination_opacity);
  out[5] = CLR_OFFSET(RenderParams, width);
  out[6] = CLR_OFFSET(RenderParams, tf_size);
  out[7] = CLR_OFFSET(RenderParams, table_size);
  out[8] = CLR_OFFSET(RenderParams, table_depth);
  out[9] = CLR_OFFSET(RenderParams, light_count);
  out[10] = CLR_OFFSET(RenderParams, specular);
  out[11] = CLR_OFFSET(RenderParams, macro_dims);
}
