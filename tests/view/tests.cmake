texel_test(view_test view/orbit_camera_test.cpp view/view_script_test.cpp)
