#include "texel/model/free_space.h"

#include <cmath>
#include <optional>

namespace texel {

FreeSpace::FreeSpace(const TexelModel& model, const std::vector<int>& without)
    : model_(model), use_(model.scans.size(), true) {
  sensor_from_world_.reserve(model.scans.size());
  for (const TexelImage& s : model.scans) sensor_from_world_.push_back(s.world_from_sensor().inverse());
  for (int k : without)
    if (k >= 0 && static_cast<size_t>(k) < use_.size()) use_[static_cast<size_t>(k)] = false;
}

bool FreeSpace::seen_through(const TexelImage& self, const Vec3d& world) const {
  for (size_t k = 0; k < model_.scans.size(); ++k) {
    const TexelImage& j = model_.scans[k];
    if (!use_[k] || &j == &self || j.grid.w < 2 || j.grid.h < 2) continue;
    const Vec3d q = (sensor_from_world_[k] * world.homogeneous()).head<3>();
    const std::optional<Vec2d> uv = j.grid.position(q);
    if (!uv) continue;
    // The four samples whose centres surround the point.
    const int u0 = static_cast<int>(std::floor(uv->x() - 0.5)), v0 = static_cast<int>(std::floor(uv->y() - 0.5));
    if (u0 < 0 || v0 < 0 || u0 + 1 >= j.grid.w || v0 + 1 >= j.grid.h) continue;
    const double d = q.norm();
    const double margin = 3 * std::sqrt(2.0) * j.noise.total(d, j.theta) + 2 * d * j.theta;
    bool beyond = true;
    for (int dv = 0; dv <= 1 && beyond; ++dv)
      for (int du = 0; du <= 1 && beyond; ++du)
        beyond = j.valid(u0 + du, v0 + dv) && j.range[j.index(u0 + du, v0 + dv)] > d + margin;
    if (beyond) return true;
  }
  return false;
}

}  // namespace texel
