// Used by tests/gpu: a deliberate error on line 4 checks that messages name file and line.
out vec4 f_color;
void main() {
  f_color = vec4(undefined_symbol);
}
