// Used by tests/gpu: checks compute, SSBOs and #include.
layout(local_size_x = 1) in;
#include "common.glsl"
layout(std430, binding = 0) buffer Out { float v[]; };
void main() {
  v[0] = srgb_to_linear(vec3(1.0)).x;
  v[1] = srgb_to_linear(vec3(0.5)).x;
}
