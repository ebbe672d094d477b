#include "methods/ours/fast_verify.h"

#include <cmath>
#include <stdexcept>
#include <thread>

namespace grop::ours {

namespace {

constexpr int kMaxK = 64;

// One hypothesis. Compiled for AVX2+FMA and for the baseline, chosen at load time (GCC
// function multi-versioning), so the binary stays portable.
// dst += wt * src over KD floats; KD (the embedding size, 32 in the paper) is fixed at compile
// time so the loop is fully vectorised. The three accumulators of one voxel can be the same plane
// position (h == d for two of them), so each blend is its own loop: dst and src never alias, but
// the destinations may.
template <int KD>
inline void Blend(float* __restrict__ dst, const float* __restrict__ src, float wt) {
  for (int k = 0; k < KD; ++k) dst[k] += wt * src[k];
}

template <int KD>
__attribute__((target_clones("arch=haswell", "default"))) float ScoreOne(
    const float* r, int s, const float* __restrict__ u, const float* b1, const float* w2,
    const float* b2, const float* query, float* acc) {
  constexpr int kd = KD;
  const int planes = s * s;
  for (int p = 0; p < planes; ++p)
    for (int k = 0; k < kd; ++k) acc[p * kd + k] = b1[k];
  const int stride_y = 3 * s * kd;  // floats per voxel in u
  // Normalised coordinate of index i (align_corners = false): (2 i + 1) / s - 1; sample point
  // q = R^T x with x = (x_w, y_h, z_d); back to index space: ((q + 1) s - 1) / 2.
  auto coord = [s](int i) { return (2.0f * i + 1.0f) / s - 1.0f; };
  for (int d = 0; d < s; ++d) {
    const float z = coord(d);
    for (int h = 0; h < s; ++h) {
      const float y = coord(h);
      for (int w = 0; w < s; ++w) {
        const float x = coord(w);
        // R^T x: rows of R^T are the columns of R (r is row-major 3x3).
        const float qx = r[0] * x + r[3] * y + r[6] * z;
        const float qy = r[1] * x + r[4] * y + r[7] * z;
        const float qz = r[2] * x + r[5] * y + r[8] * z;
        const float fx = ((qx + 1.0f) * s - 1.0f) * 0.5f;
        const float fy = ((qy + 1.0f) * s - 1.0f) * 0.5f;
        const float fz = ((qz + 1.0f) * s - 1.0f) * 0.5f;
        const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy)),
                  z0 = static_cast<int>(std::floor(fz));
        const float tx = fx - x0, ty = fy - y0, tz = fz - z0;
        float* acc_d = acc + (h * s + w) * kd;  // plane position of the D projection
        float* acc_h = acc + (d * s + w) * kd;  // of the H projection
        float* acc_w = acc + (d * s + h) * kd;  // of the W projection
        for (int cz = 0; cz < 2; ++cz) {
          const int zi = z0 + cz;
          if (zi < 0 || zi >= s) continue;
          const float wz = cz ? tz : 1.0f - tz;
          for (int cy = 0; cy < 2; ++cy) {
            const int yi = y0 + cy;
            if (yi < 0 || yi >= s) continue;
            const float wzy = wz * (cy ? ty : 1.0f - ty);
            for (int cx = 0; cx < 2; ++cx) {
              const int xi = x0 + cx;
              if (xi < 0 || xi >= s) continue;
              const float wt = wzy * (cx ? tx : 1.0f - tx);
              const float* uy = u + ((zi * s + yi) * s + xi) * stride_y;
              const float* ud = uy + (0 * s + d) * kd;
              const float* uh = uy + (1 * s + h) * kd;
              const float* uw = uy + (2 * s + w) * kd;
              Blend<KD>(acc_d, ud, wt);
              Blend<KD>(acc_h, uh, wt);
              Blend<KD>(acc_w, uw, wt);
            }
          }
        }
      }
    }
  }
  // ReLU, second 1x1 conv, L2 normalisation, cosine with the query, mean over positions.
  float total = 0;
  float e[kMaxK];
  for (int p = 0; p < planes; ++p) {
    const float* a = acc + p * kd;
    for (int k = 0; k < kd; ++k) e[k] = b2[k];
    for (int j = 0; j < kd; ++j) {
      const float aj = a[j] > 0 ? a[j] : 0.0f;
      const float* col = w2 + j * kd;  // w2 stored [in j][out k]
      for (int k = 0; k < kd; ++k) e[k] += col[k] * aj;
    }
    float nn = 0, dot = 0;
    const float* qp = query + p * kd;
    for (int k = 0; k < kd; ++k) {
      nn += e[k] * e[k];
      dot += e[k] * qp[k];
    }
    total += dot / std::max(std::sqrt(nn), 1e-12f);
  }
  return total / planes;
}

}  // namespace

FastVerifier::FastVerifier(OursNet& net, const torch::Tensor& vol_q, const torch::Tensor& vol_r) {
  const OursConfig& c = net->config;
  if (!c.aggregation) throw std::invalid_argument("FastVerifier needs the aggregation module");
  torch::NoGradGuard ng;
  s_ = c.feature_size;
  k_ = c.agg_dim;
  if (k_ != 16 && k_ != 32 && k_ != 64)
    throw std::invalid_argument("FastVerifier: agg_dim must be 16, 32 or 64");
  const int64_t ch = vol_r.size(1), s = s_;
  // W1 [K, 3*C*S] with channel index axis*C*S + c*S + slice -> [C, 3, S, K].
  const torch::Tensor w1 = net->agg1->weight.detach()
                               .view({k_, 3, ch, s})
                               .permute({2, 1, 3, 0})
                               .reshape({ch, 3 * s * k_});
  const torch::Tensor vr = vol_r.detach()[0].reshape({ch, s * s * s}).transpose(0, 1);  // [S^3, C]
  const torch::Tensor u = vr.matmul(w1).contiguous();  // [S^3, 3*S*K]
  u_.assign(u.data_ptr<float>(), u.data_ptr<float>() + u.numel());
  const torch::Tensor b1 = net->agg1->bias.detach().contiguous();
  b1_.assign(b1.data_ptr<float>(), b1.data_ptr<float>() + b1.numel());
  const torch::Tensor w2 = net->agg2->weight.detach().view({k_, k_}).transpose(0, 1).contiguous();
  w2_.assign(w2.data_ptr<float>(), w2.data_ptr<float>() + w2.numel());
  const torch::Tensor b2 = net->agg2->bias.detach().contiguous();
  b2_.assign(b2.data_ptr<float>(), b2.data_ptr<float>() + b2.numel());
  const torch::Tensor q = net->Embed(vol_q)[0].reshape({k_, s * s}).transpose(0, 1).contiguous();
  query_.assign(q.data_ptr<float>(), q.data_ptr<float>() + q.numel());
}

torch::Tensor FastVerifier::Score(const torch::Tensor& rots) const {
  const torch::Tensor r = rots.to(torch::kFloat32).contiguous();
  const int64_t m = r.size(0);
  torch::Tensor out = torch::empty({m}, torch::kFloat32);
  const float* rp = r.data_ptr<float>();
  float* op = out.data_ptr<float>();
  auto score = [&](int64_t begin, int64_t end) {
    std::vector<float> acc(static_cast<size_t>(s_) * s_ * k_);
    for (int64_t i = begin; i < end; ++i) {
      const float* ri = rp + 9 * i;
      op[i] = k_ == 32   ? ScoreOne<32>(ri, s_, u_.data(), b1_.data(), w2_.data(), b2_.data(),
                                      query_.data(), acc.data())
              : k_ == 16 ? ScoreOne<16>(ri, s_, u_.data(), b1_.data(), w2_.data(), b2_.data(),
                                        query_.data(), acc.data())
                         : ScoreOne<64>(ri, s_, u_.data(), b1_.data(), w2_.data(), b2_.data(),
                                        query_.data(), acc.data());
    }
  };
  // Hypotheses split evenly over LibTorch's intra-op thread count (std::thread: this LibTorch
  // build's parallel_for ran on one thread).
  const int64_t threads =
      std::max<int64_t>(1, std::min<int64_t>(torch::get_num_threads(), m / 256));
  std::vector<std::thread> pool;
  for (int64_t t = 1; t < threads; ++t)
    pool.emplace_back(score, m * t / threads, m * (t + 1) / threads);
  score(0, m / threads);
  for (auto& t : pool) t.join();
  return out;
}

}  // namespace grop::ours
