texel_test(io_test io/native_dataset_test.cpp io/image_io_test.cpp io/output_paths_test.cpp)
texel_test(io_bad_input_test io/bad_input_fixture.cpp io/bad_input_json_test.cpp io/bad_input_image_test.cpp
  io/bad_input_odd_test.cpp io/bad_input_cli_test.cpp)
target_link_libraries(io_bad_input_test PRIVATE ${OpenCV_LIBS})  # the tests encode JPEG/TIFF fixtures
texel_test(io_importers_test io/importers_test.cpp io/importer_quirks_test.cpp io/importer_refusals_test.cpp io/pose_geometry_test.cpp
  io/importer_fixtures.cpp)
texel_test(io_interrupt_gltest io/interrupt_test.cpp)  # runs texel synth (GL)
