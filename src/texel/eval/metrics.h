#pragma once
// Image fidelity metrics (DESIGN.md §8, issue 5): PSNR and SSIM of 8-bit RGB over a mask,
// coverage, and compositing of straight-alpha RGBA on black.
//
// Inputs are RGB8 or RGBA8. An RGBA input is first composited on black by its own alpha
// (straight alpha, rounded to 8 bits), so pixels a renderer left uncovered count as errors.
// A mask is a 1-channel image of the same size, non-zero = inside; nullptr = every pixel.
#include <cstddef>  // before image.h, which uses size_t without including it

#include "texel/core/image.h"

namespace texel::eval {

// c' = round(c * a / 255) per RGB channel; an RGB input is returned as it is. Result: RGB8.
ImageU8 composite_on_black(const ImageU8& img);

// 255 where alpha > 127 (the ground-truth foreground rule), else 0; RGB inputs: all 255.
ImageU8 alpha_mask(const ImageU8& img);

// Number of non-zero pixels of a mask (all pixels of an image of that size when mask is null).
size_t mask_count(const ImageU8* mask, int w, int h);

// Mean squared error over the mask and the three RGB channels, in 8-bit units squared.
// NaN when the mask is empty.
double mse(const ImageU8& a, const ImageU8& b, const ImageU8* mask = nullptr);

// PSNR = 10 log10(255^2 / MSE) in dB, peak 255. +infinity for identical images, NaN for an
// empty mask.
double psnr(const ImageU8& a, const ImageU8& b, const ImageU8* mask = nullptr);

// The per-pixel SSIM map (Wang et al. 2004): 11x11 Gaussian window, sigma 1.5, K1 = 0.01,
// K2 = 0.03, L = 255, population (not sample) covariances, computed on each RGB channel and
// averaged over the channels. Near the image border the window is truncated to the pixels
// inside the image and renormalised (so a full-image mean includes border pixels, unlike
// implementations that crop a 5-pixel border).
ImageF ssim_map(const ImageU8& a, const ImageU8& b);

// Mean of ssim_map over the mask: 1 for identical images, NaN for an empty mask.
double ssim(const ImageU8& a, const ImageU8& b, const ImageU8* mask = nullptr);

// Fraction of the mask where `rendered` (RGBA) is covered (alpha > 127). NaN for an empty
// mask; RGB inputs count as fully covered.
double coverage(const ImageU8& rendered, const ImageU8* mask = nullptr);

}  // namespace texel::eval
