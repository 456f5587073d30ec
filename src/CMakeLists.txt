# One library, `texel`; each module lists its own sources in sources.cmake.
add_library(texel STATIC)
target_include_directories(texel PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(texel
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt
  PRIVATE ${OpenCV_LIBS} assimp::assimp TBB::tbb PkgConfig::EPOXY PkgConfig::EGL glfw PkgConfig::IMGUI
          nanoflann::nanoflann PkgConfig::LIBPNG PkgConfig::LIBJPEG)
target_compile_definitions(texel PUBLIC TEXEL_VERSION="${PROJECT_VERSION}")

include(texel/core/sources.cmake)
include(texel/io/sources.cmake)
include(texel/model/sources.cmake)
include(texel/gpu/sources.cmake)
include(texel/render/sources.cmake)
include(texel/synth/sources.cmake)
include(texel/eval/sources.cmake)
include(texel/view/sources.cmake)
include(texel/register/sources.cmake OPTIONAL)
