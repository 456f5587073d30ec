// False colour for scalar views (reliability, xray depth complexity).
// A perceptually ordered ramp (dark blue -> teal -> yellow) for reliability false colour, linear light.
vec3 false_color(float x) {
  const vec3 stops[5] = vec3[5](vec3(0.060, 0.004, 0.093), vec3(0.036, 0.106, 0.288), vec3(0.018, 0.319, 0.280),
                                vec3(0.240, 0.620, 0.080), vec3(0.960, 0.840, 0.010));
  float s = clamp(x, 0.0, 1.0) * 4.0;
  int i = min(int(s), 3);
  return mix(stops[i], stops[i + 1], s - float(i));
}
