// Empty on purpose: the translation unit that builds the precompiled <torch/torch.h> shared by
// every target that includes LibTorch (grop_torch_pch, grop_torch_cxx in CMakeLists.txt).
