# sources of texel/eval
target_sources(texel PRIVATE texel/eval/metrics.cpp texel/eval/protocol.cpp texel/eval/report_images.cpp
  texel/eval/evaluate.cpp texel/eval/report.cpp texel/eval/bench.cpp texel/eval/demo.cpp)
