# sources of texel/render
