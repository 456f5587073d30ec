#pragma once
// `texel register` (docs/REGISTER.md): refines every scan's pose of a model. Pairwise
// point-to-plane ICP between overlapping scans, then a global step (a pose graph over the pairwise
// results and a joint least-squares refinement over all overlapping pairs) with one scan held
// fixed. Degenerate input (one scan, no overlapping pair, a degree of freedom left unconstrained,
// or a refinement that does not lower the residual) leaves every pose unchanged and says why.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "texel/model/texel_image.h"
#include "texel/register/icp.h"

namespace texel::reg {

struct RegisterOptions {
  size_t fix_scan = 0;                       // the anchor: its pose is kept
  Method method = Method::PointToPlane;
  int max_iterations = 20;                   // per coarse-to-fine stage, and of the joint step
  double max_correspondence_distance = 0.1;  // metres: the coarsest stage and the overlap test
  int stride = 0;                            // subsampling of the range grid; 0 = automatic: about 80k points per scan, 1..4
  double min_overlap = 0.1;                  // a pair is used when this fraction of its points correspond
  int max_neighbours = 10;                   // pairs kept per scan, half of largest overlap, half spread
                                             // over the rest (select_pairs); 0 = every overlapping pair
  double degenerate_ratio = 1e-4;            // a scan whose point-to-plane shape matrix has a smaller
                                             // min / max eigenvalue ratio leaves a direction unconstrained
  double degenerate_noise_ratio = 0.9;       // ... or whose weakest direction is constrained less than
                                             // this many times what its normals' noise alone gives
                                             // (a noisy plane: 0.47-0.64; docs/REGISTER.md) while
  double degenerate_noise_eigen = 0.01;      // its eigenvalue ratio is below this (planes to 2x the
                                             // default synth noise: 4e-3; rooms, captures: 0.017+)
  double wandered_gate = 1.0;                // the joint step may move a scan's points by at most this many
                                             //   finest correspondence gates, else the overlap did not hold it
  double diverged_overlap = 0.5;             // a pair overlapping >= 10 % at the input that keeps less
                                             // than this fraction of its overlap: the refinement diverged
  bool progress = true;                      // a progress bar on stderr (terminals only)
  // Throws texel::Error with a one-line message on a bad value.
  void check(size_t scans) const;
};

struct PairReport {
  size_t a = 0, b = 0;
  double overlap_before = 0, overlap_after = 0;  // fraction of points with an inlier correspondence
  double rms_before = 0, rms_after = 0;          // RMS point-to-plane residual of the inliers (m)
  double distance = 0;                           // correspondence distance these are measured at (m)
  int iterations = 0;                            // pairwise ICP iterations
};

// The first pair that overlapped at least 10 % at the input poses and kept less than `fraction`
// of that overlap after refinement (a refinement that diverged into a wrong minimum), if any.
std::optional<size_t> diverged_pair(const std::vector<PairReport>& pairs, double fraction);

// The pairs registered among those that overlap (a, b < scans): each scan keeps K =
// max_neighbours of its pairs, a pair staying when either scan keeps it: its ceil(K/2) of largest
// overlap and floor(K/2) spread evenly over the rest by overlap rank (loop closures that tie
// distant parts of the model together); then the pairs of a maximum spanning forest by overlap,
// so the kept pairs connect every scan that all the pairs connect (two rooms joined by one weak
// doorway pair stay joined). K <= 0 keeps every pair.
struct PairOverlap {
  size_t a, b;
  double overlap;
};
std::vector<bool> select_pairs(size_t scans, const std::vector<PairOverlap>& pairs, int max_neighbours);

struct ScanReport {
  size_t index = 0;
  std::string name;
  bool fixed = false, refined = false;  // refined: moved by this run (false when unchanged)
  double rotation_deg = 0, translation_m = 0;  // the correction: rotation angle, sensor-origin shift
  double eigen_ratio = 0;               // constraint of its pairs (min / max eigenvalue, see above)
  double noise_ratio = 0;               // weakest constraint / normal-noise floor (0 = no overlap)
  // 1-sigma uncertainty of the refined pose relative to the fixed scan, from the sensors' range
  // noise model (the joint step's Fisher information): rotation angle, sensor-origin position.
  double sigma_deg = 0, sigma_m = 0;
  // Against the dataset's true_poses.json (`texel synth` writes one), relative to the fixed scan:
  // the rotation angle and sensor-origin distance of the pose before and after; -1 without one.
  double truth_before_deg = -1, truth_before_m = -1, truth_after_deg = -1, truth_after_m = -1;
};

struct RegisterReport {
  bool refined = false;      // poses were changed
  std::string message;       // why not, when !refined ("" otherwise)
  std::string method;
  size_t fix_scan = 0;
  int stride = 1;
  size_t points = 0;         // subsampled points over all scans
  size_t pairs_left_out = 0;  // overlapping pairs that --max-neighbours left out (select_pairs)
  int max_neighbours = 0;
  int rounds = 1;             // pairwise + pose graph + joint rounds (2: the joint step's move was beyond the gate)
  size_t first_round_scan = 0;        // with 2 rounds: the scan the first round's joint step moved farthest
  double first_round_moved_m = 0;     // ... and by how much from the pose graph's solution
  bool has_truth = false;    // register_dataset found a true_poses.json that matches the scans
  std::vector<PairReport> pairs;
  std::vector<ScanReport> scans;
  double loss_before = 0, loss_after = 0;  // mean Tukey loss over all pairs' points (noise units)
  int joint_iterations = 0;
  // The joint step's last move was below the convergence threshold. A slow drift to the iteration
  // limit (a one-face view of a box: 0.5 mm per iteration after 20) marks a weakly constrained direction.
  bool joint_converged = true;
  double joint_last_step = 0;  // largest rotation (rad) or translation (m) of that last move
  // The joint step's cost stopped falling (StallGuard), or its last step at --max-iterations raised
  // it, and its poses went back to those of its lowest cost. joint_best_iteration: the moves in the poses
  // kept (0: the pose graph's solution, which 7-Scenes keeps; joint_iterations when the last
  // poses are kept). joint_last_step is then the last of those moves.
  bool joint_stalled = false;
  int joint_best_iteration = 0;
  double joint_moved_m = 0;    // largest displacement of a scan's points by the joint step (m)
  double seconds = 0;
};

// Refines model's poses in place (unchanged when the report says !refined). The old pose of a
// refined scan is kept in its extra keys as "texel_transform_matrix_before" (register_dataset
// writes it on every frame).
RegisterReport register_model(TexelModel& model, const RegisterOptions& opts);

// load_dataset(in), register_model, write_native_dataset(out) (always written, atomically; the
// same poses when nothing was refined).
// `before_commit` (may be empty) sees the report before the output folder is put in place.
RegisterReport register_dataset(const std::filesystem::path& in, const std::filesystem::path& out,
                                const RegisterOptions& opts,
                                const std::function<void(const RegisterReport&)>& before_commit = {});

Method parse_method(const std::string& s);  // "point-to-plane" | "colored"; throws texel::Error
std::string to_string(Method m);

nlohmann::json report_json(const RegisterReport& r);
std::string format_report(const RegisterReport& r);

}  // namespace texel::reg
