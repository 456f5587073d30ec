texel_test(eval_test eval/metrics_test.cpp)
texel_test(eval_gltest eval/eval_gltest.cpp)
