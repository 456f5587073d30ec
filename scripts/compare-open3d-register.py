#!/usr/bin/python3
# texel register against Open3D's multiway registration on the same scans and the same overlapping
# pairs (issue 8, docs/PERFORMANCE.md "Registration"). Needs Debian's python3-open3d (run with
# /usr/bin/python3). For a `texel synth --depth-type z --depth-format png16` dataset with
# true_poses.json, both results are scored against the true poses, relative to the fixed scan.
#   scripts/compare-open3d-register.py TEXEL DATASET [--stride N] [--fix-scan K]
# Both get the same stride, correspondence distance and iteration limit; Open3D runs its tutorial's
# multiway pipeline (normals, pairwise point-to-plane ICP with a Tukey kernel coarse then fine, pose
# graph with line processes) on texel's overlapping pairs.
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import open3d as o3d

GL_TO_CV = np.diag([1.0, -1.0, -1.0, 1.0])  # OpenGL camera axes (FORMAT.md) -> OpenCV's


def load_frames(dataset):
    meta = json.load(open(os.path.join(dataset, "transforms.json")))
    intr = meta.get("depth_intrinsics") or {k: meta[k] for k in ("fl_x", "fl_y", "cx", "cy", "w", "h")}
    if meta.get("depth_type", "z") != "z":
        sys.exit(f"{dataset}: Open3D reads z-depth images only (texel synth --depth-type z)")
    unit = meta.get("depth_unit_scale_factor", 0.001)
    frames = []
    for f in meta["frames"]:
        path = os.path.join(dataset, f["depth_file_path"])
        if not path.endswith(".png"):
            sys.exit(f"{path}: Open3D reads 16-bit PNG depth (texel synth --depth-format png16)")
        frames.append((path, np.array(f["transform_matrix"], dtype=float) @ GL_TO_CV))
    return intr, unit, frames


def relative_errors(poses, truth, fix):
    """Per scan: rotation (degrees) and translation (metres) of the pose relative to the fixed scan."""
    out = []
    for k in range(len(poses)):
        est = np.linalg.inv(poses[fix]) @ poses[k]
        tru = np.linalg.inv(truth[fix]) @ truth[k]
        d = np.linalg.inv(tru) @ est
        angle = np.degrees(np.arccos(np.clip((np.trace(d[:3, :3]) - 1) / 2, -1, 1)))
        out.append((angle, np.linalg.norm(d[:3, 3])))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("texel")
    ap.add_argument("dataset")
    ap.add_argument("--stride", type=int, default=0, help="0 = texel's automatic stride, for both")
    ap.add_argument("--fix-scan", type=int, default=0)
    ap.add_argument("--max-correspondence-distance", type=float, default=0.1)
    ap.add_argument("--max-iterations", type=int, default=20)
    a = ap.parse_args()

    # texel first: its report names the overlapping pairs that Open3D then registers too.
    out = tempfile.mkdtemp()
    t0 = time.perf_counter()
    run = subprocess.run([a.texel, "register", a.dataset, "--out", os.path.join(out, "reg"), "--json",
                          "--stride", str(a.stride), "--fix-scan", str(a.fix_scan)],
                         capture_output=True, text=True)
    texel_wall = time.perf_counter() - t0
    if run.returncode != 0:
        sys.exit(f"texel register failed: {run.stderr.strip()}")
    report = json.loads(run.stdout)
    stride = report["stride"]  # Open3D samples the grid as texel did
    pairs = [(p["a"], p["b"]) for p in report["pairs"]]
    texel_poses = [np.array(f["transform_matrix"], dtype=float) @ GL_TO_CV
                   for f in json.load(open(os.path.join(out, "reg", "transforms.json")))["frames"]]

    intr, unit, frames = load_frames(a.dataset)
    cam = o3d.camera.PinholeCameraIntrinsic(int(intr["w"]), int(intr["h"]), intr["fl_x"], intr["fl_y"],
                                            intr["cx"], intr["cy"])
    d_max = a.max_correspondence_distance
    t0 = time.perf_counter()
    clouds = []
    for path, _ in frames:
        pc = o3d.geometry.PointCloud.create_from_depth_image(o3d.io.read_image(path), cam, np.eye(4),
                                                              depth_scale=1.0 / unit, depth_trunc=1e3,
                                                              stride=stride)
        pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=d_max / 2, max_nn=30))
        pc.orient_normals_towards_camera_location(np.zeros(3))
        clouds.append(pc)
    t_clouds = time.perf_counter() - t0

    # Pairwise point-to-plane ICP with a Tukey kernel, coarse then fine (as texel's stages), then
    # Open3D's pose graph (Levenberg-Marquardt, line processes), the fixed scan as reference.
    graph = o3d.pipelines.registration.PoseGraph()
    for _, pose in frames:
        graph.nodes.append(o3d.pipelines.registration.PoseGraphNode(pose))
    t0 = time.perf_counter()
    for i, j in pairs:
        init = np.linalg.inv(frames[i][1]) @ frames[j][1]  # j's points into i's frame
        tr = init
        for dist in (d_max, d_max / 4):
            est = o3d.pipelines.registration.TransformationEstimationPointToPlane(
                o3d.pipelines.registration.TukeyLoss(k=dist / 2))
            r = o3d.pipelines.registration.registration_icp(
                clouds[j], clouds[i], dist, tr, est,
                o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=a.max_iterations))
            tr = r.transformation
        info = o3d.pipelines.registration.get_information_matrix_from_point_clouds(clouds[j], clouds[i],
                                                                                 d_max / 4, tr)
        graph.edges.append(o3d.pipelines.registration.PoseGraphEdge(j, i, tr, info, uncertain=abs(i - j) > 1))
    t_pairs = time.perf_counter() - t0
    t0 = time.perf_counter()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    o3d.pipelines.registration.global_optimization(
        graph, o3d.pipelines.registration.GlobalOptimizationLevenbergMarquardt(),
        o3d.pipelines.registration.GlobalOptimizationConvergenceCriteria(),
        o3d.pipelines.registration.GlobalOptimizationOption(max_correspondence_distance=d_max / 4,
                                                            edge_prune_threshold=0.25,
                                                            reference_node=a.fix_scan))
    t_graph = time.perf_counter() - t0
    o3d_poses = [n.pose for n in graph.nodes]

    print(f"{a.dataset}: {len(frames)} scans, {len(pairs)} overlapping pairs (texel's), stride {stride}")
    print(f"texel register: {texel_wall:.2f} s wall (CLI: load, register, write), {report['seconds']:.2f} s registration")
    print(f"Open3D 0.16 multiway: {t_clouds + t_pairs + t_graph:.2f} s (clouds + normals {t_clouds:.2f}, "
          f"pairwise ICP {t_pairs:.2f}, pose graph {t_graph:.2f})")
    truth_file = os.path.join(a.dataset, "true_poses.json")
    if os.path.exists(truth_file):
        truth = [np.array(f["transform_matrix_true"], dtype=float) @ GL_TO_CV
                 for f in json.load(open(truth_file))["frames"]]
        for name, poses in (("input", [p for _, p in frames]), ("texel", texel_poses), ("Open3D", o3d_poses)):
            e = relative_errors(poses, truth, a.fix_scan)
            print(f"{name:>7}: worst error {max(x[0] for x in e):.3f} deg / {1000 * max(x[1] for x in e):.2f} mm, "
                  f"mean {np.mean([x[0] for x in e]):.3f} deg / {1000 * np.mean([x[1] for x in e]):.2f} mm")


if __name__ == "__main__":
    main()
