add_executable(texel_cli
  main.cpp
  commands.h
  cli_errors.cpp
  stdout_check.cpp
  stdout_check.h
  cmd_info.cpp
  cmd_convert.cpp
  cmd_export.cpp
  cmd_render.cpp
  render_options.cpp
  render_options.h
  cmd_synth.cpp
  cmd_eval.cpp
  cmd_bench.cpp
  cmd_view.cpp
  cmd_demo.cpp
  cmd_register.cpp)
set_target_properties(texel_cli PROPERTIES OUTPUT_NAME texel)
target_link_libraries(texel_cli PRIVATE texel CLI11::CLI11)
