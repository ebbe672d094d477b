# grop_baselines: the feature-matching baselines (`sparse`, `dense`) and their shared two-view
# geometry, and the in-plane rotation search (`inplane`). Depends on grop_core only. Debian's
# OpenCV 4.6 build ships no xfeatures2d (no DAISY, BEBLID or SURF), so the detectors and
# descriptors come from features2d, the flow from video.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc features2d flann calib3d video)

add_library(grop_baselines
  dense.cc
  image_mask.cc
  inplane.cc
  register.cc
  relative_pose.cc
  sparse.cc
  zsp_geometry.cc
)
target_include_directories(grop_baselines PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(grop_baselines
  PUBLIC grop_core
  PRIVATE opencv_features2d opencv_flann opencv_calib3d opencv_video)

if(NOT GROP_WITH_TORCH)
  return()
endif()

# grop_learned_baselines: RelPose (energy-based) and direct regression on LibTorch, sharing the
# training stack (grop_learn) and the 3D-aware method's encoder (grop_ours), so that "same
# encoder, same data, same budget" holds by construction.
add_library(grop_learned_baselines
  learned/pair_encoder.cc
  learned/turn_back.cc
  learned/regress.cc
  learned/relpose.cc
)
target_compile_definitions(grop_learned_baselines PRIVATE GROP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(grop_learned_baselines PUBLIC grop_learned_config grop_ours grop_learn)

# grop_xfeat_baselines: the feature-matching baselines on pretrained networks (`xfeat-lg`,
# `xfeat-dense`) and ZSP (`zsp`, on XFeat's dense descriptors and depth): XFeat and LighterGlue
# (grop_nets, LibTorch) with the geometry above.
add_library(grop_xfeat_baselines xfeat_matching.cc zsp.cc)
target_link_libraries(grop_xfeat_baselines PUBLIC grop_baselines grop_nets
  PRIVATE opencv_video)
grop_torch_cxx(grop_learned_baselines grop_xfeat_baselines)
