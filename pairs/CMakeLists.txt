# grop_pairs: the pair protocols (LINEMOD, LM-O, Objaverse-style, GROP-Synth) and box jitter.
add_library(grop_pairs depth.cc protocols.cc synth.cc)
target_link_libraries(grop_pairs PUBLIC grop_core grop_renderers)
