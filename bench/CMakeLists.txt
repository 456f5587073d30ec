add_executable(texel_bench bench_main.cpp)
target_link_libraries(texel_bench PRIVATE texel benchmark::benchmark)
