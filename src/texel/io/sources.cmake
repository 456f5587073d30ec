target_sources(texel PRIVATE
  texel/io/atomic_file.cpp
  texel/io/image_probe.cpp
  texel/io/image_io.cpp
  texel/io/native_dataset.cpp
  texel/io/dataset.cpp
  texel/io/ply_export.cpp)
target_sources(texel PRIVATE texel/io/dataset_info.cpp texel/io/json_parse.cpp)
target_sources(texel PRIVATE texel/io/import_common.cpp texel/io/import_redwood.cpp texel/io/import_7scenes.cpp
  texel/io/import_tum.cpp texel/io/import_stanford.cpp texel/io/import_kitti.cpp)
