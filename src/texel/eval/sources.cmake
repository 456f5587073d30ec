# sources of texel/eval
