#pragma once
// The JSON forms texel writes for a pose and for camera intrinsics (FORMAT.md), shared by the
// native writer, synth and register so every dataset texel writes spells them alike.
#include <nlohmann/json.hpp>

#include "texel/core/camera.h"

namespace texel {

// A 4x4 matrix as four rows.
nlohmann::json matrix_to_json(const Mat4d& m);

// fl_x, fl_y, cx, cy, w, h (+ camera_model OPENCV and k1..k4, p1, p2 when distorted) into `frame`.
void put_intrinsics(nlohmann::json& frame, const Intrinsics& k);

}  // namespace texel
