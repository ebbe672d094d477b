# Learned methods on LibTorch. grop_learn (grop/learn/) is the shared layer for every learned
# method: tensor conversions and, later, the training stack; grop_ours is the 3D-aware verifier.

add_library(grop_learn ${PROJECT_SOURCE_DIR}/grop/learn/tensor.cc)
target_link_libraries(grop_learn PUBLIC grop_core ${TORCH_LIBRARIES})
# LibTorch's headers trip -Wextra in places we do not control.
target_compile_options(grop_learn PUBLIC -Wno-unused-parameter)

add_library(grop_ours ours/model.cc)
target_link_libraries(grop_ours PUBLIC grop_learn)
