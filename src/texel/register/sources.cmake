target_sources(texel PRIVATE
  texel/register/icp.cpp
  texel/register/pose_graph.cpp
  texel/register/register.cpp)
