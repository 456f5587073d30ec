#pragma once
// High-frequency procedural textures for the built-in scene: each object gets a distinct
// pattern, so blur, misregistration and seams show up as colour error in evaluation.
#include "texel/synth/scene.h"

namespace texel::synth {

enum class Pattern { Parquet, Bricks, Dots, Mosaic, Stripes, Globe, Zigzag, Bands, Checker };

// A size x size RGBA8 (sRGB, opaque) texture of the pattern; it tiles seamlessly when repeated.
// The pattern is fixed (no seed): the scene is the same in every run.
Texture make_pattern_texture(Pattern pattern, int size = 256);

}  // namespace texel::synth
