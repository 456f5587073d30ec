target_sources(texel PRIVATE
  texel/gpu/context.cpp
  texel/gpu/shader.cpp)
# Shaders are .glsl files under src/shaders, embedded into the binary at build time.
set(TEXEL_SHADERS
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/common.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/test_fill.comp.glsl
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/test_broken.frag.glsl)
texel_embed_shaders(TEXEL_EMBEDDED ${TEXEL_SHADERS})
target_sources(texel PRIVATE ${TEXEL_EMBEDDED})
