texel_test(gpu_gltest gpu/context_gltest.cpp)
