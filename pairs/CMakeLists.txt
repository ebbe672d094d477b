# grop_pairs: the pair protocols (LINEMOD, LM-O, Objaverse-style, GROP-Synth, posed photo
# captures) and box jitter.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
add_library(grop_pairs capture.cc capture_formats.cc depth.cc protocols.cc synth.cc)
target_link_libraries(grop_pairs PUBLIC grop_core grop_renderers PRIVATE opencv_calib3d)
