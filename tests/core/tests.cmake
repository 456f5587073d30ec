texel_test(core_test core/camera_test.cpp core/tessellate_test.cpp core/lens_test.cpp core/error_test.cpp)
