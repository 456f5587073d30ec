# sources of texel/synth
target_sources(texel PRIVATE
  texel/synth/builtin_scene.cpp
  texel/synth/mesh_builder.cpp
  texel/synth/poses.cpp
  texel/synth/procedural_texture.cpp
  texel/synth/scene.cpp
  texel/synth/scene_check.cpp
  texel/synth/scene_import.cpp
  texel/synth/scene_renderer.cpp
  texel/synth/sensor.cpp
  texel/synth/synthesize.cpp)
