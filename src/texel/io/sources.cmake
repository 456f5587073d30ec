target_sources(texel PRIVATE
  texel/io/atomic_file.cpp
  texel/io/image_probe.cpp
  texel/io/image_io.cpp
  texel/io/native_dataset.cpp
  texel/io/dataset.cpp
  texel/io/ply_export.cpp)
target_sources(texel PRIVATE texel/io/dataset_info.cpp)
