# sources of texel/synth
