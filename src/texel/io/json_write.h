#pragma once
// The JSON forms texel writes for a pose and for camera intrinsics (FORMAT.md), shared by the
// native writer, synth and register so every dataset texel writes spells them alike.
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "texel/core/camera.h"

namespace texel {

// A 4x4 matrix as four rows.
nlohmann::json matrix_to_json(const Mat4d& m);

// fl_x, fl_y, cx, cy, w, h (+ camera_model OPENCV and k1..k4, p1, p2 when distorted) into `frame`.
void put_intrinsics(nlohmann::json& frame, const Intrinsics& k);

// The text of a report (info, eval, bench, register --json, the viewer's stats): bytes that are
// not UTF-8 (a Linux path may hold any) are written as U+FFFD, which JSON can hold.
// Any nlohmann JSON type (bench's ordered_json keeps its keys' order).
template <class Json>
std::string report_json_text(const Json& j, int indent = 2) {
  return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

// The text of a dataset's JSON file: a string in it that is not UTF-8 (an imported file's name)
// cannot be stored as the path it is, so it is refused, naming `file` and the string.
std::string dataset_json_text(const nlohmann::json& j, const std::filesystem::path& file);

}  // namespace texel
