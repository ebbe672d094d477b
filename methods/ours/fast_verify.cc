#include "methods/ours/fast_verify.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "grop/learn/tensor.h"

namespace grop::ours {

namespace {

constexpr int kMaxK = 64;
// Hypotheses scored together by one thread (see ScoreBatch); their accumulators take
// kBatch * S^2 * K floats (128 KiB at the paper's sizes), which stay in L2 beside the three
// table slices one output voxel reads.
constexpr int kBatch = 16;

// L floats (8 or 16): GCC lowers the operators for the instruction set of the function they are
// inlined into. Loads and stores go through memcpy (unaligned). 16 floats are one AVX-512
// register; for AVX2 and the baseline the kernels use 8 (one AVX2 register): with 16, GCC kept
// the accumulators of the 3 planes x (32 / 16) blocks in memory on AVX2 and BM_OursFastScore/50000
// took 7.8 s on 1 thread of an AMD EPYC (Zen 3, no AVX-512), against 2.9 s with 8.
template <int L>
struct Vec;
template <>
struct Vec<8> {
  typedef float type __attribute__((vector_size(32)));
};
template <>
struct Vec<16> {
  typedef float type __attribute__((vector_size(64)));
};

// Trilinear sampling of an S^3 grid at the output voxel whose normalised centre is (x, y, z),
// rotated by r (row-major 3x3): calls corner(voxel index, weight) for each of the eight corners
// around the sample point q = R^T (x, y, z) that lies inside the grid (zero padding: the others
// contribute nothing, as in grid_sample). Index space (align_corners = false): ((q + 1) s - 1) / 2.
template <typename Corner>
__attribute__((always_inline)) inline void ForEachCorner(const float* r, int s, float x, float y,
                                                         float z, Corner&& corner) {
  // R^T x: rows of R^T are the columns of R.
  const float qx = r[0] * x + r[3] * y + r[6] * z;
  const float qy = r[1] * x + r[4] * y + r[7] * z;
  const float qz = r[2] * x + r[5] * y + r[8] * z;
  const float fx = ((qx + 1.0f) * s - 1.0f) * 0.5f;
  const float fy = ((qy + 1.0f) * s - 1.0f) * 0.5f;
  const float fz = ((qz + 1.0f) * s - 1.0f) * 0.5f;
  const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy)),
            z0 = static_cast<int>(std::floor(fz));
  const float tx = fx - x0, ty = fy - y0, tz = fz - z0;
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
        corner((zi * s + yi) * s + xi, wzy * (cx ? tx : 1.0f - tx));
      }
    }
  }
}

// Normalised coordinate of grid index i (align_corners = false).
inline float Coord(int i, int s) {
  return (2.0f * i + 1.0f) / s - 1.0f;
}

// Each kernel is a body inlined into three wrappers: AVX-512 (x86-64-v4, 16 lanes), AVX2 + FMA
// (x86-64-v3, 8 lanes) and the baseline (8 lanes), the best chosen at run time by the CPU's
// feature bits (CpuLevel). Not GCC's target_clones, which compiles one body, hence one vector
// width, for every level; and its "arch=haswell" clone was chosen by the CPU model
// (__builtin_cpu_is), so every AVX2 machine that is not a Haswell, AMD's Zen included, ran the
// baseline. v4 and v3 do the same operations on each channel in the same order, multiply-adds
// fused in both (the baseline has no FMA, so its last bits may differ); the v4 body is the one
// the kernels had before (not re-measured here: this machine has no AVX-512). clang before 16 lacks
// the ISA-level names of __builtin_cpu_supports (its sanitizer build, scripts/fuzz.sh, compiles the
// baseline only).
#if defined(__clang__) && __clang_major__ < 16
#define GROP_DISPATCH 0
#else
#define GROP_DISPATCH 1
#endif

#if GROP_DISPATCH
// 2: x86-64-v4 (AVX-512), 1: x86-64-v3 (AVX2, FMA), 0: the baseline.
int CpuLevel() {
  static const int level = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("x86-64-v4") ? 2 : __builtin_cpu_supports("x86-64-v3") ? 1 : 0;
  }();
  return level;
}
#endif

// Adds to accs [nb][S*S][K] the first aggregation conv's contributions (without its bias) of nb
// hypotheses: for every output voxel, the trilinear blends of the three table slices it reads,
// into its three plane positions. Shared by inference (ScoreBatchBody) and training (GatherBody).
//
// Loop order and accumulation are what make it fast (2.8 to 3 times the straightforward loop of
// one hypothesis at a time that blended each corner straight into the plane accumulator; see
// BM_OursFastScore):
// - the output voxel (d, h, w) is the outer loop and the batch the inner one, so the table slices
//   that voxel reads (axis D slice d, axis H slice h, axis W slice w: 3 x 64 KiB) stay in cache
//   across the batch; the table is laid out [axis][slice][voxel][K] for that reason;
// - the eight trilinear corners are summed in registers, and each of the three plane
//   accumulators is read and written once per voxel, not once per corner (the per-corner version
//   spent its time waiting on store-to-load forwarding).
// Per hypothesis the order of the floating-point additions depends only on the hypothesis, not on
// the batch it is in or the thread count: results are bit-identical for any threading.
template <int KD, int L>
__attribute__((always_inline)) inline void AccumulatePlanes(const float* rs, int nb, int s,
                                                            const float* __restrict__ u,
                                                            float* __restrict__ accs) {
  typedef typename Vec<L>::type VecL;  // L floats
  constexpr int kd = KD, nv = KD / L;
  const int planes = s * s, s3 = s * s * s;
  for (int d = 0; d < s; ++d) {
    const float z = Coord(d, s);
    const float* ud = u + static_cast<size_t>(0 * s + d) * s3 * kd;
    for (int h = 0; h < s; ++h) {
      const float y = Coord(h, s);
      const float* uh = u + static_cast<size_t>(1 * s + h) * s3 * kd;
      for (int w = 0; w < s; ++w) {
        const float x = Coord(w, s);
        const float* uw = u + static_cast<size_t>(2 * s + w) * s3 * kd;
        for (int b = 0; b < nb; ++b) {
          // Blends for the plane positions (h, w) of the D projection, (d, w) of H, (d, h) of W.
          VecL ad[nv] = {}, ah[nv] = {}, aw[nv] = {};
          ForEachCorner(rs + 9 * b, s, x, y, z, [&](int voxel, float wt) {
            const int vi = voxel * kd;
#pragma GCC unroll 4
            for (int j = 0; j < nv; ++j) {
              VecL vd, vh, vw;
              std::memcpy(&vd, ud + vi + L * j, sizeof(VecL));
              std::memcpy(&vh, uh + vi + L * j, sizeof(VecL));
              std::memcpy(&vw, uw + vi + L * j, sizeof(VecL));
              ad[j] += wt * vd;
              ah[j] += wt * vh;
              aw[j] += wt * vw;
            }
          });
          // The three positions can coincide (h == d, ...): added one after the other.
          float* acc = accs + static_cast<size_t>(b) * planes * kd;
          const VecL* blends[3] = {ad, ah, aw};
          float* dsts[3] = {acc + (h * s + w) * kd, acc + (d * s + w) * kd, acc + (d * s + h) * kd};
          for (int a = 0; a < 3; ++a)
#pragma GCC unroll 4
            for (int j = 0; j < nv; ++j) {
              VecL v;
              std::memcpy(&v, dsts[a] + L * j, sizeof(VecL));
              v += blends[a][j];
              std::memcpy(dsts[a] + L * j, &v, sizeof(VecL));
            }
        }
      }
    }
  }
}

// Scores nb <= kBatch hypotheses (rs: nb row-major 3x3 rotations) into out, with vectors of L
// floats; inlined into one wrapper per instruction set (above), so the binary stays portable.
template <int KD, int L>
__attribute__((always_inline)) inline void ScoreBatchBody(const float* rs, int nb, int s,
                                                          const float* __restrict__ u,
                                                          const float* b1, const float* w2,
                                                          const float* b2, const float* query,
                                                          float* __restrict__ accs, float* out) {
  constexpr int kd = KD;
  const int planes = s * s;
  for (int b = 0; b < nb; ++b)
    for (int p = 0; p < planes; ++p)
      for (int k = 0; k < kd; ++k) accs[(b * planes + p) * kd + k] = b1[k];
  AccumulatePlanes<KD, L>(rs, nb, s, u, accs);
  // ReLU, second 1x1 conv, L2 normalisation, cosine with the query, mean over positions.
  float e[kMaxK];
  for (int b = 0; b < nb; ++b) {
    float total = 0;
    for (int p = 0; p < planes; ++p) {
      const float* a = accs + (static_cast<size_t>(b) * planes + p) * kd;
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
    out[b] = total / planes;
  }
}

// The ablation without the aggregation module (aggregation=false): the cosine of the raw
// volumes, per voxel over the KD channels, averaged over the S^3 voxels (OursNet::Embed
// normalises each voxel's channel vector; a voxel that samples only padding is 0 and adds 0).
// u: the reference volume [S^3][KD]; query: the normalised query volume [S^3][KD]. The whole
// volume is 32 KiB at the paper's sizes, so one hypothesis at a time stays in L1.
template <int KD, int L>
__attribute__((always_inline)) inline float RawScoreBody(const float* r, int s,
                                                         const float* __restrict__ u,
                                                         const float* __restrict__ query) {
  typedef typename Vec<L>::type VecL;  // L floats
  constexpr int kd = KD, nv = KD / L;
  float total = 0;
  for (int d = 0; d < s; ++d) {
    const float z = Coord(d, s);
    for (int h = 0; h < s; ++h) {
      const float y = Coord(h, s);
      for (int w = 0; w < s; ++w) {
        const float x = Coord(w, s);
        VecL a[nv] = {};
        ForEachCorner(r, s, x, y, z, [&](int voxel, float wt) {
          const float* src = u + voxel * kd;
#pragma GCC unroll 4
          for (int j = 0; j < nv; ++j) {
            VecL v;
            std::memcpy(&v, src + L * j, sizeof(VecL));
            a[j] += wt * v;
          }
        });
        const float* qv = query + ((d * s + h) * s + w) * kd;
        float nn = 0, dot = 0;
        for (int j = 0; j < nv; ++j)
          for (int k = 0; k < L; ++k) {
            nn += a[j][k] * a[j][k];
            dot += a[j][k] * qv[L * j + k];
          }
        total += dot / std::max(std::sqrt(nn), 1e-12f);
      }
    }
  }
  return total / (s * s * s);
}

// GROP_DISPATCHED(RET, NAME, BODY, (PARAMS), (ARGS)) defines NAME<KD>(PARAMS): BODY<KD, 16>
// compiled for x86-64-v4, BODY<KD, 8> for x86-64-v3 and for the baseline, the best chosen at run
// time by the CPU's feature bits (CpuLevel). ARGS passes PARAMS' names on.
#if GROP_DISPATCH
#define GROP_DISPATCHED(RET, NAME, BODY, PARAMS, ARGS)            \
  template <int KD>                                               \
  __attribute__((target("arch=x86-64-v4"))) RET NAME##V4 PARAMS { \
    return BODY<KD, 16> ARGS;                                     \
  }                                                               \
  template <int KD>                                               \
  __attribute__((target("arch=x86-64-v3"))) RET NAME##V3 PARAMS { \
    return BODY<KD, 8> ARGS;                                      \
  }                                                               \
  template <int KD>                                               \
  RET NAME PARAMS {                                               \
    if (CpuLevel() == 2) return NAME##V4<KD> ARGS;                \
    if (CpuLevel() == 1) return NAME##V3<KD> ARGS;                \
    return BODY<KD, 8> ARGS;                                      \
  }
#else
#define GROP_DISPATCHED(RET, NAME, BODY, PARAMS, ARGS) \
  template <int KD>                                    \
  RET NAME PARAMS {                                    \
    return BODY<KD, 8> ARGS;                           \
  }
#endif

// ScoreBatch<KD>: scores nb <= kBatch hypotheses; RawScore<KD>: one hypothesis without the
// aggregation module.
GROP_DISPATCHED(void, ScoreBatch, ScoreBatchBody,
                (const float* rs, int nb, int s, const float* __restrict__ u, const float* b1,
                 const float* w2, const float* b2, const float* query, float* __restrict__ accs,
                 float* out),
                (rs, nb, s, u, b1, w2, b2, query, accs, out))
GROP_DISPATCHED(float, RawScore, RawScoreBody,
                (const float* r, int s, const float* __restrict__ u,
                 const float* __restrict__ query),
                (r, s, u, query))

// Training's differentiable path (FastTrainScores): the linear part of ScoreBatchBody alone, the
// first aggregation conv's pre-activation planes of nb hypotheses without its bias,
// out[b][plane][k] = sum over output voxels x and axes a whose plane position is p of the
// trilinear blend of u[a][slice_a(x)] at R_b^T x; and its adjoint, which scatters the planes'
// gradients back into u's gradient with the same weights. Both keep AccumulatePlanes' loop order
// (voxel outer, batch inner) for the same cache reasons; the order of every float addition
// depends only on the hypotheses and their batch of kBatch, never on the thread count.
template <int KD, int L>
__attribute__((always_inline)) inline void GatherBody(const float* rs, int nb, int s,
                                                      const float* __restrict__ u,
                                                      float* __restrict__ out) {
  std::fill_n(out, static_cast<size_t>(nb) * s * s * KD, 0.0f);
  AccumulatePlanes<KD, L>(rs, nb, s, u, out);
}

// The adjoint of GatherBody: du[a][slice_a(x)][corner] += weight * grad[b][plane_a(x)], over the
// nb hypotheses' output voxels and corners. du accumulates (the caller zeroes it once per pair).
template <int KD, int L>
__attribute__((always_inline)) inline void ScatterBody(const float* rs, int nb, int s,
                                                       const float* __restrict__ grad,
                                                       float* __restrict__ du) {
  typedef typename Vec<L>::type VecL;
  constexpr int kd = KD, nv = KD / L;
  const int planes = s * s, s3 = s * s * s;
  for (int d = 0; d < s; ++d) {
    const float z = Coord(d, s);
    float* ud = du + static_cast<size_t>(0 * s + d) * s3 * kd;
    for (int h = 0; h < s; ++h) {
      const float y = Coord(h, s);
      float* uh = du + static_cast<size_t>(1 * s + h) * s3 * kd;
      for (int w = 0; w < s; ++w) {
        const float x = Coord(w, s);
        float* uw = du + static_cast<size_t>(2 * s + w) * s3 * kd;
        for (int b = 0; b < nb; ++b) {
          const float* g = grad + static_cast<size_t>(b) * planes * kd;
          VecL gd[nv], gh[nv], gw[nv];
          for (int j = 0; j < nv; ++j) {
            std::memcpy(&gd[j], g + (h * s + w) * kd + L * j, sizeof(VecL));
            std::memcpy(&gh[j], g + (d * s + w) * kd + L * j, sizeof(VecL));
            std::memcpy(&gw[j], g + (d * s + h) * kd + L * j, sizeof(VecL));
          }
          ForEachCorner(rs + 9 * b, s, x, y, z, [&](int voxel, float wt) {
            const int vi = voxel * kd;
#pragma GCC unroll 4
            for (int j = 0; j < nv; ++j) {
              VecL vd, vh, vw;
              std::memcpy(&vd, ud + vi + L * j, sizeof(VecL));
              std::memcpy(&vh, uh + vi + L * j, sizeof(VecL));
              std::memcpy(&vw, uw + vi + L * j, sizeof(VecL));
              vd += wt * gd[j];
              vh += wt * gh[j];
              vw += wt * gw[j];
              std::memcpy(ud + vi + L * j, &vd, sizeof(VecL));
              std::memcpy(uh + vi + L * j, &vh, sizeof(VecL));
              std::memcpy(uw + vi + L * j, &vw, sizeof(VecL));
            }
          });
        }
      }
    }
  }
}

GROP_DISPATCHED(void, Gather, GatherBody,
                (const float* rs, int nb, int s, const float* __restrict__ src,
                 float* __restrict__ dst),
                (rs, nb, s, src, dst))
GROP_DISPATCHED(void, Scatter, ScatterBody,
                (const float* rs, int nb, int s, const float* __restrict__ src,
                 float* __restrict__ dst),
                (rs, nb, s, src, dst))

// Runs f with KD as a compile-time constant (the agg_dim values Supports admits).
template <typename F>
void WithK(int k, F&& f) {
  if (k == 32)
    f(std::integral_constant<int, 32>());
  else if (k == 16)
    f(std::integral_constant<int, 16>());
  else
    f(std::integral_constant<int, 64>());
}

// planes = GatherPlanes(u, rots): u [B, 3*S, S^3, K] (axis, slice; reference voxel; channel),
// rots [B, M, 3, 3] (constants: no gradient) -> [B, M, S*S, K]. Backward gives u's gradient.
class GatherPlanes : public torch::autograd::Function<GatherPlanes> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& u,
                               const torch::Tensor& rots) {
    TORCH_CHECK(u.device().is_cpu() && u.scalar_type() == torch::kFloat32 &&
                    rots.device().is_cpu() && rots.scalar_type() == torch::kFloat32,
                "FastTrainScores: float32 tensors on the CPU only");
    const torch::Tensor uc = u.contiguous(), rc = rots.contiguous();
    const int64_t b = uc.size(0), s = uc.size(1) / 3, k = uc.size(3), m = rc.size(1);
    const int64_t unit = static_cast<int64_t>(uc.size(1)) * uc.size(2) * k;  // one pair's table
    torch::Tensor out = torch::empty({b, m, s * s, k}, uc.options());
    const float* up = uc.data_ptr<float>();
    const float* rp = rc.data_ptr<float>();
    float* op = out.data_ptr<float>();
    const int64_t per_pair = (m + kBatch - 1) / kBatch;  // hypothesis batches per pair
    // Every (pair, batch of kBatch hypotheses) is independent: shared out over the threads.
    learn::ParallelRanges(b * per_pair, torch::get_num_threads(), 4, [&](int64_t lo, int64_t hi) {
      for (int64_t t = lo; t < hi; ++t) {
        const int64_t i = t / per_pair, j0 = (t % per_pair) * kBatch;
        const int nb = static_cast<int>(std::min<int64_t>(kBatch, m - j0));
        WithK(static_cast<int>(k), [&](auto kd) {
          Gather<decltype(kd)::value>(rp + 9 * (i * m + j0), nb, static_cast<int>(s), up + i * unit,
                                      op + (i * m + j0) * s * s * k);
        });
      }
    });
    ctx->save_for_backward({rc});
    ctx->saved_data["u_sizes"] = uc.sizes();
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    if (!grads[0].defined()) return {torch::Tensor(), torch::Tensor()};
    const torch::Tensor rc = ctx->get_saved_variables()[0];
    const std::vector<int64_t> sizes = ctx->saved_data["u_sizes"].toIntVector();
    const torch::Tensor g = grads[0].contiguous();
    const int64_t b = sizes[0], s = sizes[1] / 3, k = sizes[3], m = rc.size(1);
    const int64_t unit = sizes[1] * sizes[2] * k;
    torch::Tensor du = torch::zeros(sizes, g.options());
    const float* gp = g.data_ptr<float>();
    const float* rp = rc.data_ptr<float>();
    float* dp = du.data_ptr<float>();
    // One pair's gradient table is written by one thread, its hypotheses in order: the sums
    // do not depend on the thread count.
    learn::ParallelRanges(b, torch::get_num_threads(), 1, [&](int64_t lo, int64_t hi) {
      for (int64_t i = lo; i < hi; ++i)
        for (int64_t j0 = 0; j0 < m; j0 += kBatch) {
          const int nb = static_cast<int>(std::min<int64_t>(kBatch, m - j0));
          WithK(static_cast<int>(k), [&](auto kd) {
            Scatter<decltype(kd)::value>(rp + 9 * (i * m + j0), nb, static_cast<int>(s),
                                         gp + (i * m + j0) * s * s * k, dp + i * unit);
          });
        }
    });
    return {du, torch::Tensor()};
  }
};

}  // namespace

FastVerifier::FastVerifier(OursNet& net, const torch::Tensor& vol_q, const torch::Tensor& vol_r) {
  const OursConfig& c = net->config;
  if (!Supports(c))
    throw std::invalid_argument(
        "FastVerifier: needs agg_dim 16, 32 or 64, or without aggregation c3d_out 16 or 32");
  torch::NoGradGuard ng;
  s_ = c.feature_size;
  if (!c.aggregation) {
    raw_ = true;
    k_ = c.c3d_out;
    const int64_t s3 = static_cast<int64_t>(s_) * s_ * s_;
    const torch::Tensor vr = vol_r.detach()[0].reshape({k_, s3}).transpose(0, 1).contiguous();
    u_.assign(vr.data_ptr<float>(), vr.data_ptr<float>() + vr.numel());
    const torch::Tensor q = net->Embed(vol_q)[0].transpose(0, 1).contiguous();  // [S^3, C]
    query_.assign(q.data_ptr<float>(), q.data_ptr<float>() + q.numel());
    return;
  }
  k_ = c.agg_dim;
  const int64_t ch = vol_r.size(1), s = s_;
  // W1 [K, 3*C*S] with channel index axis*C*S + c*S + slice -> [3, S, C, K].
  const torch::Tensor w1 = net->agg1->weight.detach()
                               .view({k_, 3, ch, s})
                               .permute({1, 3, 2, 0})
                               .reshape({3 * s, ch, k_});
  const torch::Tensor vr = vol_r.detach()[0].reshape({ch, s * s * s}).transpose(0, 1);  // [S^3, C]
  const torch::Tensor u = vr.matmul(w1).contiguous();  // [3*S, S^3, K] (batched over axis, slice)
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
    if (raw_) {
      for (int64_t i = begin; i < end; ++i)
        op[i] = k_ == 16 ? RawScore<16>(rp + 9 * i, s_, u_.data(), query_.data())
                         : RawScore<32>(rp + 9 * i, s_, u_.data(), query_.data());
      return;
    }
    std::vector<float> accs(static_cast<size_t>(kBatch) * s_ * s_ * k_);
    for (int64_t i = begin; i < end; i += kBatch) {
      const int nb = static_cast<int>(std::min<int64_t>(kBatch, end - i));
      WithK(k_, [&](auto kd) {
        ScoreBatch<decltype(kd)::value>(rp + 9 * i, nb, s_, u_.data(), b1_.data(), w2_.data(),
                                        b2_.data(), query_.data(), accs.data(), op + i);
      });
    }
  };
  // Hypotheses split evenly over LibTorch's intra-op thread count, at least 256 per thread.
  learn::ParallelRanges(m, torch::get_num_threads(), 256, score);
  return out;
}

torch::Tensor FastTrainScores(OursNet& net, const torch::Tensor& vr, const torch::Tensor& vq,
                              const torch::Tensor& rots) {
  const OursConfig& c = net->config;
  if (!FastVerifier::SupportsTraining(c))
    throw std::invalid_argument(
        "FastTrainScores: needs the aggregation module with agg_dim 16, "
        "32 or 64");
  const int64_t b = vr.size(0), ch = vr.size(1), s = vr.size(2), k = c.agg_dim;
  const int64_t s3 = s * s * s;
  // W1 [K, 3*C*S], channel index axis*C*S + c*S + slice (OursNet::Embed's concatenation) ->
  // [3*S, C, K]; u = V_r W1 per (axis, slice): [B, 3*S, S^3, K]. All of it in autograd.
  const torch::Tensor w1 =
      net->agg1->weight.view({k, 3, ch, s}).permute({1, 3, 2, 0}).reshape({3 * s, ch, k});
  const torch::Tensor vrf = vr.reshape({b, ch, s3}).transpose(1, 2);  // [B, S^3, C]
  const torch::Tensor u = torch::matmul(vrf.unsqueeze(1), w1.unsqueeze(0));
  const torch::Tensor planes =
      GatherPlanes::apply(u, rots.detach().to(torch::kFloat32));  // [B, M, S*S, K]
  torch::Tensor a = torch::relu(planes + net->agg1->bias);
  torch::Tensor e = torch::matmul(a, net->agg2->weight.view({k, k}).t()) + net->agg2->bias;
  e = torch::nn::functional::normalize(e, torch::nn::functional::NormalizeFuncOptions().dim(-1));
  // The query's embedding [B, K, S, S] as [B, 1, S*S, K].
  const torch::Tensor eq = net->Embed(vq).view({b, k, s * s}).transpose(1, 2).unsqueeze(1);
  return (e * eq).sum(-1).mean(-1);
}

}  // namespace grop::ours
