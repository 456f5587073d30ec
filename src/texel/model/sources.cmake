target_sources(texel PRIVATE
  texel/model/texel_image.cpp
  texel/model/tessellate.cpp
  texel/model/free_space.cpp
  texel/model/lod.cpp
  texel/model/boundary.cpp)
