#pragma once
// The simulated sensors: a ladar (Gaussian beam footprint, mixed pixels at edges, range noise
// sigma0 + sigma1 r^2, dropout, maximum range) and the colour camera's sRGB encoding.
#include <cstdint>

#include "texel/core/camera.h"
#include "texel/core/image.h"
#include "texel/core/srgb.h"  // linear_to_srgb8
#include "texel/synth/scene_renderer.h"

namespace texel::synth {

struct LadarOptions {
  double sigma0 = 0.002;     // range noise at r = 0 (metres, one sigma)
  double sigma1 = 0.0015;    // range noise growth: sigma = sigma0 + sigma1 r^2
  double beam_sigma = 0.5;   // Gaussian beam footprint, ladar pixels (0 = one exact ray per pixel)
  double dropout = 0;        // probability that a return is lost
  double max_range = 0;      // returns beyond are lost (metres, 0 = no limit)
  int max_oversample = 9;    // upper bound on the beam's high-resolution sampling factor
};

// The oversampling factor for a beam: odd (so a high-resolution sample sits on every ladar
// pixel centre), at least 2 samples per beam sigma, within [3, max_oversample] and the GL size
// (the render, max(w, h) * m plus a margin of beam_radius on each side, fits max_size).
int beam_oversample(double beam_sigma, int w, int h, int max_oversample, int max_size);

// The footprint's truncation radius (3 sigma) in high-resolution samples; 0 without a beam.
int beam_radius(double beam_sigma, int oversample);

// Range image (metres along each pixel's centre ray; 0 = no return) of a ladar at k.
// With a beam, the scene is rendered at `beam_oversample` times the resolution and each pixel is
// the Gaussian-weighted mean range of the hits in its footprint (truncated at 3 sigma; the render
// has a margin of beam_radius samples around the image so border footprints are whole), so pixels
// across a depth edge get a mixed depth; a pixel whose footprint is less than half hits is no
// return. Then noise N(0, sigma0 + sigma1 r^2) and dropout are drawn from `seed`, one normal and
// one uniform per pixel in row-major order, whether or not the pixel has a return.
ImageF simulate_ladar(const SceneRenderer& renderer, const Intrinsics& k, const Mat4d& world_from_sensor,
                      const LadarOptions& opts, uint64_t seed);

// The beam footprint step alone: hi is a high-resolution range image (1 channel or the first of
// several; 0 = no hit) at `oversample` times w x h plus `pad` samples on every side. Samples
// beyond hi are outside the footprint (it is renormalised over the rest).
ImageF beam_footprint(const ImageF& hi, int w, int h, int oversample, double beam_sigma, double max_range, int pad = 0);

// A scan's colour image: premultiplied linear RGBA composited over black, RGB8 sRGB.
ImageU8 encode_scan_color(const ImageF& premultiplied_rgba);

// A ground-truth view: RGBA8 with straight alpha = coverage (colour 0 where uncovered).
ImageU8 encode_truth_color(const ImageF& premultiplied_rgba);

}  // namespace texel::synth
