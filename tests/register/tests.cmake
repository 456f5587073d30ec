texel_test(register_test register/register_test.cpp)
texel_test(register_gltest register/register_gltest.cpp)
