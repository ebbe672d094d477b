# Learned methods on LibTorch. grop_learn (grop/learn/) is the shared layer for every learned
# method: tensor conversions and, later, the training stack; grop_ours is the 3D-aware verifier.

# grop_learned_config: the learned methods' configurations (ours, and the learned baselines'
# in baselines/learned/) and the config.json beside their weights, read, checked and written
# without LibTorch, and the training hypotheses' draw they configure (grop/learn/hypotheses.h):
# what reads only those (tests/fuzz/fuzz_weights_config, their tests) builds in seconds. The
# libraries below link it, so their users see no change.
add_library(grop_learned_config
  ${PROJECT_SOURCE_DIR}/grop/learn/config_fields.cc
  ${PROJECT_SOURCE_DIR}/grop/learn/hypotheses.cc
  ${PROJECT_SOURCE_DIR}/grop/learn/weights_file.cc
  ours/config.cc
  ${PROJECT_SOURCE_DIR}/baselines/learned/config.cc)
target_link_libraries(grop_learned_config PUBLIC grop_core)

if(NOT GROP_WITH_TORCH)
  return()
endif()

add_library(grop_learn
  ${PROJECT_SOURCE_DIR}/grop/learn/data.cc
  ${PROJECT_SOURCE_DIR}/grop/learn/modes.cc
  ${PROJECT_SOURCE_DIR}/grop/learn/pointwise_conv.cc
  ${PROJECT_SOURCE_DIR}/grop/learn/tensor.cc
  ${PROJECT_SOURCE_DIR}/grop/learn/trainer.cc)
target_link_libraries(grop_learn PUBLIC grop_core grop_learned_config ${TORCH_LIBRARIES})
# LibTorch's headers trip -Wextra in places we do not control.
target_compile_options(grop_learn PUBLIC -Wno-unused-parameter)

add_library(grop_ours ours/model.cc ours/method.cc ours/fast_verify.cc)
target_compile_definitions(grop_ours PRIVATE GROP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(grop_ours PUBLIC grop_learned_config grop_learn grop_nets)
grop_torch_cxx(grop_learn grop_ours)
