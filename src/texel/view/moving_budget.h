#pragma once
// What the viewer gives up while the camera moves so that frames stay near a target time
// (issue 6): first resolution (each axis by sqrt(target / measured), damped), and only when that
// is at its floor, scans (the renderer's --max-scans: the least reliable for the view go first,
// scan_select.h). Coming back, scans return before resolution grows. The measure is the whole
// frame as the user sees it (render, panel, swap).
#include <algorithm>

namespace texel::view {

// The smallest resolution scale dynamic resolution goes to while the camera moves.
inline constexpr double kMinMovingScale = 0.2;
// The fewest scans a moving frame keeps (one scan alone shows every hole it has).
inline constexpr int kMinMovingScans = 2;

class MovingBudget {
 public:
  // max_scale: the largest scale (--moving-scale); target_ms 0 = fixed scale, all scans.
  MovingBudget(double max_scale, double target_ms)
      : max_scale_(max_scale), min_scale_(std::min(kMinMovingScale, max_scale)), target_ms_(target_ms),
        scale_(max_scale) {}

  double scale() const { return scale_; }
  // The renderer's max_scans for a moving frame: 0 = all.
  int max_scans() const { return max_scans_; }

  // After a moving frame that took frame_ms and drew `drawn` scans.
  void update(double frame_ms, int drawn);

 private:
  double max_scale_, min_scale_, target_ms_;
  double scale_;
  int max_scans_ = 0;
};

}  // namespace texel::view
