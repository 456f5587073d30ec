// texel synth: scene geometry seen from a camera or ladar. The sensor-frame position is passed
// on so the fragment shader can write linear metric range / z directly (no depth-buffer
// linearisation): perspective-correct interpolation of a position on a planar triangle gives
// the exact point where the sample's ray meets it.
layout(location = 0) in vec3 a_position;  // world frame
layout(location = 1) in vec2 a_uv;
layout(location = 2) in vec4 a_color;     // linear vertex colour (white where the mesh has none)

uniform mat4 u_clip_from_world;
uniform mat4 u_sensor_from_world;  // OpenGL camera axes: looks along -z

out vec3 v_pos_sensor;
out vec2 v_uv;
out vec4 v_color;

void main() {
  v_pos_sensor = (u_sensor_from_world * vec4(a_position, 1.0)).xyz;
  v_uv = a_uv;
  v_color = a_color;
  gl_Position = u_clip_from_world * vec4(a_position, 1.0);
}
