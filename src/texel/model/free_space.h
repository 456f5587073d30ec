#pragma once
// Free-space evidence against stretched triangles (DESIGN.md §4, "Discontinuities"): a triangle
// whose centre another scan sees through, to a surface farther away, is not surface. It is
// typically a skirt across a depth edge, or a mixed pixel's triangle hanging in mid-air.
#include <cstddef>
#include <vector>

#include "texel/model/texel_image.h"

namespace texel {

class FreeSpace {
 public:
  // Evidence from every scan of `model` except those in `without` (0-based; e.g. the scan a
  // leave-one-out view holds out, so that it does not shape the model it is compared with).
  // The model must outlive this object.
  explicit FreeSpace(const TexelModel& model, const std::vector<int>& without = {});
  // True when a pinhole or spherical scan other than `self` sees past `world` along its ray: all
  // four samples around the point's projection have returns beyond it by more than
  // 3 sqrt(2) sigma_j(d) plus two sample footprints (d: the point's range from scan j).
  bool seen_through(const TexelImage& self, const Vec3d& world) const;

 private:
  const TexelModel& model_;
  std::vector<Mat4d> sensor_from_world_;
  std::vector<bool> use_;
};

// Triangles with rho above this are tested against free space (rho <= 1: as short as a surface's).
constexpr double kFreeSpaceRho = 1.0;

}  // namespace texel
