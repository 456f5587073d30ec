# sources of texel/render
target_sources(texel PRIVATE
  texel/render/render_names.cpp
  texel/render/gpu_scans.cpp
  texel/render/frame.cpp
  texel/render/compositor.cpp
  texel/render/fragment_lists.cpp
  texel/render/scan_select.cpp
  texel/render/gpu_report.cpp
  texel/render/view_math.cpp
  texel/render/view_select.cpp
  texel/render/lens_warp.cpp
  texel/render/renderer.cpp)
