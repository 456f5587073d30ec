# The renderer (issue 3). All need a GL context.
add_library(texel_render_test_support STATIC render/scenes.cpp render/render_support.cpp)
target_link_libraries(texel_render_test_support PUBLIC texel_test_support)
texel_test(render_gltest render/ranking_gltest.cpp render/golden_gltest.cpp render/compositor_gltest.cpp
  render/cli_gltest.cpp render/real_capture_gltest.cpp render/lens_gltest.cpp render/silhouette_gltest.cpp)
target_link_libraries(render_gltest PRIVATE texel_render_test_support)
target_compile_definitions(render_gltest PRIVATE TEXEL_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/render/golden"
  TEXEL_GOLDEN_FAILURES="${CMAKE_CURRENT_BINARY_DIR}/golden-failures")
texel_test(reliability_gltest render/reliability_gltest.cpp)
# The renderer at scale (issue 7): LOD pyramid and scan selection (CPU), lists / xray / LOD (GL).
texel_test(render_scale_test render/scale_test.cpp)
texel_test(render_view_math_test render/view_math_test.cpp)
target_link_libraries(render_scale_test PRIVATE texel_render_test_support)
texel_test(render_scale_gltest render/scale_gltest.cpp)
target_link_libraries(render_scale_gltest PRIVATE texel_render_test_support)
