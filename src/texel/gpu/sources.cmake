# sources of texel/gpu
