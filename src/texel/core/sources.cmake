target_sources(texel PRIVATE
  texel/core/camera.cpp
  texel/core/lens.cpp
  texel/core/error.cpp
  texel/core/interrupt.cpp
  texel/core/log.cpp)
