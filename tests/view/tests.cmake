texel_test(view_test view/orbit_camera_test.cpp view/view_script_test.cpp view/moving_budget_test.cpp)
# The viewer runs in a window: these tests start it under xvfb-run when there is no DISPLAY.
texel_test(viewer_gltest view/viewer_gltest.cpp)
