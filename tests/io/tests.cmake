texel_test(io_test io/native_dataset_test.cpp io/image_io_test.cpp)
