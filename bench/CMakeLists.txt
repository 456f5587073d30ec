add_executable(texel_bench bench_main.cpp)
target_link_libraries(texel_bench PRIVATE texel benchmark::benchmark)
target_compile_definitions(texel_bench PRIVATE TEXEL_BENCH_DATA="${PROJECT_SOURCE_DIR}/tests/data")
target_sources(texel_bench PRIVATE bench_register.cpp)
