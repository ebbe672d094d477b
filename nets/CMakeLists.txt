# grop_nets: pretrained networks shared by several methods, ported to LibTorch, with their
# published weights read from the shipped ONNX files (nets/weights/, Apache-2.0; provenance in
# nets/weights/README.md) through Debian's libonnx-dev protobuf classes.
#   onnx_weights  ONNX initializers -> tensors, shape-checked
#   xfeat         XFeat backbone and heads (Potje et al., CVPR 2024): keypoints, descriptors
#   lighterglue   LighterGlue (LightGlue-style matcher for XFeat descriptors)
find_package(ONNX REQUIRED)
find_package(Protobuf REQUIRED)

add_library(grop_nets
  lighterglue.cc
  onnx_weights.cc
  xfeat.cc
)
target_compile_definitions(grop_nets PRIVATE GROP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(grop_nets PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(grop_nets PUBLIC grop_learn PRIVATE onnx_proto protobuf::libprotobuf)
grop_torch_cxx(grop_nets)
