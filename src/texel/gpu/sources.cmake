target_sources(texel PRIVATE
  texel/gpu/context.cpp
  texel/gpu/limits.cpp
  texel/gpu/shader.cpp
  texel/gpu/window.cpp)
# Shaders are .glsl files under src/shaders, embedded into the binary at build time.
set(TEXEL_SHADERS
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/common.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/reliability.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/scan_common.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/view_ray.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/scan_textures.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/composite.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/scan.vert.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/scan.frag.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/fullscreen.vert.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/projective.frag.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/layers.frag.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/layers_front.frag.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/layers_composite.frag.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/layer_targets.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/layer_rank.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/color.frag.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/resolve.frag.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/octahedral.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/fragment_list.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/lists.frag.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/false_color.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/accumulation_out.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/reliability_check.comp.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/view_lines.vert.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/view_lines.frag.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/synth_scene.vert.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/synth_scene.frag.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/test_fill.comp.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/test_broken.frag.glsl)
texel_embed_shaders(TEXEL_EMBEDDED ${TEXEL_SHADERS})
target_sources(texel PRIVATE ${TEXEL_EMBEDDED})
