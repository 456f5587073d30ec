// texel synth: unlit base colour (view-independent, so ground truth is one function of the
// surface point) or, with SYNTH_RANGE defined, linear metric range and z of the sample.
in vec3 v_pos_sensor;
in vec2 v_uv;
in vec4 v_color;

uniform vec4 u_base_color;     // linear RGB factor and alpha
uniform sampler2D u_texture;   // sRGB texture: sampling returns linear light
uniform int u_has_texture;
uniform float u_alpha_cutoff;  // glTF MASK; < 0 = opaque

layout(location = 0) out vec4 f_out;

void main() {
  vec4 c = u_base_color * v_color;  // glTF: factor x texture x COLOR_0
  if (u_has_texture != 0) c *= texture(u_texture, v_uv);
  if (c.a < u_alpha_cutoff) discard;
#ifdef SYNTH_RANGE
  // r: range along the ray from the sensor origin; g: z-depth along the optical axis; a: hit.
  f_out = vec4(length(v_pos_sensor), -v_pos_sensor.z, 0.0, 1.0);
#else
  // Linear colour; alpha 1 marks a hit (coverage after supersampling).
  f_out = vec4(c.rgb, 1.0);
#endif
}
