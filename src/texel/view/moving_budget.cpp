#include "texel/view/moving_budget.h"

#include <cmath>

namespace texel::view {

void MovingBudget::update(double frame_ms, int drawn) {
  if (!(target_ms_ > 0) || !(frame_ms > 0)) return;
  const double ratio = target_ms_ / frame_ms;
  const bool at_floor = scale_ <= min_scale_ * 1.0001;
  if (ratio < 1 / 1.1 && at_floor) {
    // Too slow with resolution spent: one scan fewer (not below kMinMovingScans).
    if (drawn > kMinMovingScans) max_scans_ = std::max(kMinMovingScans, drawn - 1);
    return;
  }
  if (ratio > 1.4 && max_scans_ > 0) {
    // Well under the target with scans left out: one more, before any resolution; all again
    // (0) once the limit no longer holds anything back.
    max_scans_ = drawn < max_scans_ ? 0 : max_scans_ + 1;
    return;
  }
  if (max_scans_ > 0 && ratio > 1) return;  // hold: growing resolution would undo the scans' gain
  // Frame time goes about with the pixel count: scale each axis by sqrt(ratio), damped.
  scale_ = std::clamp(scale_ * std::clamp(std::sqrt(ratio), 0.7, 1.15), min_scale_, max_scale_);
}

}  // namespace texel::view
