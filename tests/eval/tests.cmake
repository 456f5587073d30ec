texel_test(eval_test eval/metrics_test.cpp)
