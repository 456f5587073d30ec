#pragma once
// Images through a distorting lens (the OpenCV model of camera.h). Rasterisation draws straight
// lines, so a distorted view is drawn as a pinhole canvas that covers the lens's field at no less
// than the output's pixel density, and each output pixel then takes the canvas at its undistorted
// position. The renderer's eye (render/lens_warp.h) and synth's colour camera both do this.
#include <vector>

#include "texel/core/camera.h"
#include "texel/core/image.h"

namespace texel {

struct LensWarp {
  Intrinsics output;                // the distorted camera (the key of a cached warp)
  int oversample = 1;               // sub-samples per output pixel and axis
  Intrinsics pinhole;               // the canvas to draw: no distortion, same pose
  size_t no_ray = 0;                // sub-samples the lens has no ray for (beyond a fold)
  std::vector<float> map_x, map_y;  // per sub-sample (row-major over w o x h o), its canvas position
                                    // (cv::remap's pixel units: centres at integers); far outside
                                    // where the lens has none
};

// The canvas covers every sub-sample's undistorted ray (plus a 2-pixel margin) at the output's
// focal length times `oversample`, raised where the lens magnifies (pincushion: neighbouring
// sub-samples less than 0.9 canvas pixels apart) up to max_scale, and lowered (below the output's
// density) where the canvas would exceed max_scale^2 times the sub-sample count (and 256 x 256
// pixels) or 16384 pixels
// along an axis. With oversample o,
// each output pixel is the box average of o x o bilinear samples: the canvas's anti-aliasing
// carries over instead of the blur of one bilinear sample (synth's images use 2).
LensWarp plan_lens_warp(const Intrinsics& distorted, int oversample = 1, double max_scale = 2.0);

// Resamples a canvas-sized float image (any channel count up to 4) into the distorted view:
// bilinear, or nearest (values that must not mix, such as depth at an edge or scan-id colours);
// 0 where the lens has no undistorted ray or it falls outside the canvas. Oversampled blocks are
// averaged, except a nearest 4-channel image (premultiplied labels and coverage): each block
// shows its covered sub-samples' majority label at the block's mean coverage.
ImageF warp_image(const LensWarp& warp, const ImageF& canvas, bool nearest = false);

// A canvas of (range, z-depth) per pixel centre (0 = no hit) resampled to each output pixel's own
// ray (oversample 1): where the four canvas pixels around its position hit one surface (z within
// 5 % of each other) 1/z is interpolated bilinearly, which is exact on a plane (1/z is affine in
// the image), and the range follows from z along the ray; elsewhere (a depth edge, a hole) the
// nearest canvas pixel's, so no value lies in mid-air between surfaces more than 5 % apart (closer
// ones blend across their edge, by up to 5 % of the depth). Nearest alone is off by up to half a
// canvas pixel's depth gradient (millimetres on an oblique wall).
ImageF warp_range_z(const LensWarp& warp, const ImageF& canvas);

}  // namespace texel
