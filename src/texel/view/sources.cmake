target_sources(texel PRIVATE
  texel/view/moving_budget.cpp
  texel/view/orbit_camera.cpp
  texel/view/view_script.cpp
  texel/view/sensor_overlay.cpp
  texel/view/viewer.cpp)
