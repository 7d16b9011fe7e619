// The custom kernels of the observer step (step_kernel.h): register-blocked products and the
// modal step on Eigen's packet layer, which maps to AVX-512, AVX, SSE2, NEON or plain doubles,
// whatever the build targets; a lane permutation and a few reductions use the instruction
// set's intrinsics. Not compiled with POISE_NO_CUSTOM_KERNELS. Each kernel computes what the
// reference kernel of its realization computes (reference_kernels.cc), to rounding.
#include <Eigen/Core>
#include <algorithm>
#include <string>

#include "step_kernel.h"

namespace poise::observer_internal {

namespace {

// The step's product r = K [u(k−1); y(k); x̂(k−1)], K with kBlocks packets of kLanes doubles
// per column (rows zero-padded). kSets independent sets of kBlocks accumulators live in
// registers; each column costs one broadcast and kBlocks fused multiply–adds, the columns of
// each part going round-robin over the sets. x̂(k−1), the previous step's result, comes last:
// after it arrives only ⌈n/kSets⌉ dependent multiply–adds per set and the pairwise sum of the
// sets remain. The right-hand side is read where it lies (no copies, which would cost more than
// the arithmetic at these sizes); r is packet-aligned, so the next step's broadcasts of x̂ are
// forwarded from its stores. Eigen's packet layer maps to AVX-512, AVX, SSE, NEON or plain
// doubles, whatever the build targets. Two variants with the same arithmetic in the same order
// (bit-identical results): sizes known at compile time (fully unrolled, for the observers of
// the default stage) and sizes at run time.
using Packet = Eigen::internal::packet_traits<double>::type;
constexpr int kLanes = Eigen::internal::packet_traits<double>::size;
constexpr int kSets = 4;

using Dims = StepSizes;
// Every packed buffer starts with a header of kHeader doubles (sizes and offsets), which keeps
// the coefficients that follow packet-aligned.
constexpr Index kHeader = 8;

template <int kBlocks>
struct Accumulators {
  Packet acc[kSets][kBlocks];

  EIGEN_ALWAYS_INLINE Accumulators() {
    for (int s = 0; s < kSets; ++s)
      for (int i = 0; i < kBlocks; ++i) acc[s][i] = Eigen::internal::pset1<Packet>(0.0);
  }
  template <int s>
  EIGEN_ALWAYS_INLINE void column(const double* k, double v) {
    const Packet b = Eigen::internal::pset1<Packet>(v);
    for (int i = 0; i < kBlocks; ++i)
      acc[s][i] =
          Eigen::internal::pmadd(Eigen::internal::ploadu<Packet>(k + i * kLanes), b, acc[s][i]);
  }
  // r = the pairwise sum of the sets.
  EIGEN_ALWAYS_INLINE void store(double* r) const {
    using Eigen::internal::padd;
    for (int i = 0; i < kBlocks; ++i)
      Eigen::internal::pstore(r + i * kLanes,
                              padd(padd(acc[0][i], acc[1][i]), padd(acc[2][i], acc[3][i])));
  }
};

// Sizes at run time.
template <int kBlocks>
struct DynamicGemv {
  // acc += K(:, 0 .. len) v(0 .. len), K with column stride ld; column j into set j mod kSets.
  static EIGEN_ALWAYS_INLINE void part(Accumulators<kBlocks>& a, const double* k, Index ld,
                                       const double* v, Index len) {
    static_assert(kSets == 4);
    Index j = 0;
    for (; j + 4 <= len; j += 4, k += 4 * ld) {
      a.template column<0>(k, v[j]);
      a.template column<1>(k + ld, v[j + 1]);
      a.template column<2>(k + 2 * ld, v[j + 2]);
      a.template column<3>(k + 3 * ld, v[j + 3]);
    }
    switch (len - j) {
      case 3:
        a.template column<2>(k + 2 * ld, v[j + 2]);
        [[fallthrough]];
      case 2:
        a.template column<1>(k + ld, v[j + 1]);
        [[fallthrough]];
      case 1:
        a.template column<0>(k, v[j]);
        break;
      default:
        break;
    }
  }

  static void run(const double* K, Index ld, const Dims& d, const double* u, const double* y,
                  double* r) {
    Accumulators<kBlocks> a;
    part(a, K, ld, u, d.nu);
    part(a, K + d.nu * ld, ld, y, d.ny);
    part(a, K + (d.nu + d.ny) * ld, ld, r, d.n);
    a.store(r);
  }
};

// Sizes at compile time: the same columns into the same sets in the same order.
template <int kNu, int kNy, int kN, int kNz, int kNd>
struct FixedGemv {
  static constexpr int kBlocks = (kN + kNz + kNd + kLanes - 1) / kLanes;

  template <int j, int len, int s = 0>
  static EIGEN_ALWAYS_INLINE void part(Accumulators<kBlocks>& a, const double* k, Index ld,
                                       const double* v) {
    // Full groups of kSets columns go to sets 0 … 3; a remainder of m columns to sets m−1 … 0.
    if constexpr (j < len) {
      constexpr int full = len / kSets * kSets;
      constexpr int set = j < full ? j % kSets : j - full;
      a.template column<set>(k + j * ld, v[j]);
      part<j + 1, len>(a, k, ld, v);
    }
  }

  static void run(const double* K, Index ld, const Dims&, const double* u, const double* y,
                  double* r) {
    Accumulators<kBlocks> a;
    // The dynamic variant does the remainder columns in the order m−1 … 0; the order of the
    // multiply–adds within one set is what matters, and each set gets at most one of them.
    part<0, kNu>(a, K, ld, u);
    part<0, kNy>(a, K + kNu * ld, ld, y);
    part<0, kN>(a, K + (kNu + kNy) * ld, ld, r);
    a.store(r);
  }
};

// The dense buffer: [n nu ny nz nd ld cols 0; K (ld × cols, rows zero-padded); r (ld)], r =
// [x̂; ẑ; d̂; 0…] updated in place (the kernels read all of x̂(k−1) before they write).
template <int kBlocks>
void dense_dynamic(double* w, const double* u, const double* y) {
  const Index ld = Index(w[5]), cols = Index(w[6]);
  const Dims d{Index(w[0]), Index(w[1]), Index(w[2]), Index(w[3]), Index(w[4])};
  DynamicGemv<kBlocks>::run(w + kHeader, ld, d, u, y, w + kHeader + ld * cols);
}
template <int kNu, int kNy, int kN, int kNz, int kNd>
void dense_fixed(double* w, const double* u, const double* y) {
  using Gemv = FixedGemv<kNu, kNy, kN, kNz, kNd>;
  constexpr Index ld = Gemv::kBlocks * kLanes, cols = kNu + kNy + kN;
  Gemv::run(w + kHeader, ld, Dims{}, u, y, w + kHeader + ld * cols);
}

// The kernel for the sizes: fixed for the observers of the default stage (4 actuators,
// 4 sensors, one POI, one disturbance; P1 and P2 with a 1- or 2-state disturbance model),
// dynamic for up to 4 packets per column (32 rows with AVX-512, 16 with AVX), null beyond.
StepFn small_gemv_kernel(const StepSizes& d) {
  if (d.nu == 4 && d.ny == 4 && d.nz == 1 && d.nd == 1) {
    switch (d.n) {
      case 7:
        return &dense_fixed<4, 4, 7, 1, 1>;
      case 8:
        return &dense_fixed<4, 4, 8, 1, 1>;
      case 9:
        return &dense_fixed<4, 4, 9, 1, 1>;
      case 10:
        return &dense_fixed<4, 4, 10, 1, 1>;
      default:
        break;
    }
  }
  switch ((d.n + d.nz + d.nd + kLanes - 1) / kLanes) {
    case 1:
      return &dense_dynamic<1>;
    case 2:
      return &dense_dynamic<2>;
    case 3:
      return &dense_dynamic<3>;
    case 4:
      return &dense_dynamic<4>;
    default:
      return nullptr;
  }
}

// ---- The modal realization's step.
//
// r holds x̃(k−1) in its first n lanes (padded to kP packets; the lanes n … n + no − 1 hold the
// u/y part of the output rows from the last step and meet zero coefficients). One step:
//   w = G [u(k−1); y(k)]                         (the u and y columns, four accumulator sets)
//   x̃(k) = w + λd ⊙ x̃(k−1) + λo ⊙ swap(x̃(k−1))  (per packet; swap exchanges lanes 2i, 2i+1)
//   o_i = (Cx_i · x̃(k−1)) + w_{n+i}             (the output rows, one dot product each)
// Only the two element-wise multiply–adds depend on the previous step.

// Exchanges the neighbouring lanes 2i and 2i+1 of a packet.
#if defined(EIGEN_VECTORIZE_AVX512)
constexpr bool kHaveSwapPairs = true;
// (The masked forms name their pass-through operand: GCC 12's unmasked ones warn about it.)
EIGEN_ALWAYS_INLINE Packet swap_pairs(const Packet& x) {
  return _mm512_mask_permute_pd(x, 0xFF, x, 0x55);
}
EIGEN_ALWAYS_INLINE double sum_lanes(const Packet& t) {
  const __m256d zero = _mm256_setzero_pd();
  const __m256d s = _mm256_add_pd(_mm512_mask_extractf64x4_pd(zero, 0xF, t, 0),
                                  _mm512_mask_extractf64x4_pd(zero, 0xF, t, 1));
  const __m128d s2 = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd(s, 1));
  return _mm_cvtsd_f64(_mm_add_sd(s2, _mm_unpackhi_pd(s2, s2)));
}
#define POISE_HAVE_SUM_LANES 1
#elif defined(EIGEN_VECTORIZE_AVX)
constexpr bool kHaveSwapPairs = true;
EIGEN_ALWAYS_INLINE Packet swap_pairs(const Packet& x) { return _mm256_permute_pd(x, 0x5); }
#elif defined(EIGEN_VECTORIZE_SSE2)
constexpr bool kHaveSwapPairs = true;
EIGEN_ALWAYS_INLINE Packet swap_pairs(const Packet& x) { return _mm_shuffle_pd(x, x, 1); }
#elif defined(EIGEN_VECTORIZE_NEON) && defined(__aarch64__)
constexpr bool kHaveSwapPairs = true;
EIGEN_ALWAYS_INLINE Packet swap_pairs(const Packet& x) { return vextq_f64(x, x, 1); }
#else
constexpr bool kHaveSwapPairs = false;
EIGEN_ALWAYS_INLINE Packet swap_pairs(const Packet& x) { return x; }
#endif
#ifndef POISE_HAVE_SUM_LANES
EIGEN_ALWAYS_INLINE double sum_lanes(const Packet& t) { return Eigen::internal::predux(t); }
#endif
#undef POISE_HAVE_SUM_LANES

// The modal step's coefficients, one packet-aligned buffer with ld = kP·kLanes doubles per
// column: the u and y columns G (nu + ny columns), λd, λo, the output rows' Cx_i (no columns),
// then per output a unit packet (kLanes doubles) with a one at lane (n + i) mod kLanes. The
// whole buffer: [n nu ny nz nd state out 0; the coefficients; x̃ (padded); ẑ; d̂; 0…].

template <int kP>
EIGEN_ALWAYS_INLINE void modal_step(const double* coef, Index n, Index nu, Index ny, Index nz,
                                    Index nd, const double* u, const double* y, double* r,
                                    double* z, double* dh) {
  using namespace Eigen::internal;
  constexpr Index ld = kP * kLanes;
  const double* diag = coef + (nu + ny) * ld;
  const double* off = diag + ld;
  const double* cx = off + ld;
  Accumulators<kP> a;
  DynamicGemv<kP>::part(a, coef, ld, u, nu);
  DynamicGemv<kP>::part(a, coef + nu * ld, ld, y, ny);
  Packet x[kP], w[kP];
  for (int p = 0; p < kP; ++p) x[p] = pload<Packet>(r + p * kLanes);
  for (int p = 0; p < kP; ++p) {
    w[p] = padd(padd(a.acc[0][p], a.acc[1][p]), padd(a.acc[2][p], a.acc[3][p]));
    const Packet t = pmadd(pload<Packet>(diag + p * kLanes), x[p], w[p]);
    pstore(r + p * kLanes, pmadd(pload<Packet>(off + p * kLanes), swap_pairs(x[p]), t));
  }
  // o_i = Σ lanes of (Cx_i ⊙ x̃(k−1) + e_i ⊙ w), e_i the unit packet that picks lane n + i of w:
  // all in registers (reading w_{n+i} back from r would wait on the store just issued).
  const double* unit = cx + (nz + nd) * ld;
  auto output = [&](Index i) {
    const double* ci = cx + i * ld;
    Packet t = pmul(pload<Packet>(ci), x[0]);
    for (int p = 1; p < kP; ++p) t = pmadd(pload<Packet>(ci + p * kLanes), x[p], t);
    t = pmadd(pload<Packet>(unit + i * kLanes), w[(n + i) / kLanes], t);
    return sum_lanes(t);
  };
  for (Index i = 0; i < nz; ++i) z[i] = output(i);
  for (Index i = 0; i < nd; ++i) dh[i] = output(nz + i);
}

template <int kP>
void modal_dynamic(double* w, const double* u, const double* y) {
  const Index nz = Index(w[3]);
  double* o = w + Index(w[6]);
  modal_step<kP>(w + kHeader, Index(w[0]), Index(w[1]), Index(w[2]), nz, Index(w[4]), u, y,
                 w + Index(w[5]), o, o + nz);
}

// Sizes at compile time (the observers of the default stage): the same arithmetic, unrolled.
template <int kP, int kN, int kNu, int kNy, int kNz, int kNd>
void modal_fixed(double* w, const double* u, const double* y) {
  double* o = w + Index(w[6]);
  modal_step<kP>(w + kHeader, kN, kNu, kNy, kNz, kNd, u, y, w + Index(w[5]), o, o + kNz);
}

constexpr int packets_for(int rows) { return (rows + kLanes - 1) / kLanes; }

// ---- The split modal step, for the sizes of the default stage's observers (nu = ny = 4,
// nz = nd = 1) where the build has the reductions below.
//
// The u and y columns cost one broadcast and one multiply–add per packet of rows, so rows are
// worth a packet only when they fill it. The states go in kPc column packets as above; the
// last kNr < 3 states that would start a packet of their own (the ninth state of P2 with
// AVX-512), and the two outputs, are rows of dot products with v = [u(k−1); y(k)] instead:
//   x̃_c(k) = λd ⊙ x̃_c + λo ⊙ swap(x̃_c) + G_c v              (packets of columns)
//   x̃_r(k) = λd ⊙ x̃_r (+ λo ⊙ swap(x̃_r)) + [g_i · v]_i      (the remainder packet)
//   [ẑ; d̂] = [c_i · x̃(k−1) + h_i · v]_i                      (two dot products)
// The dot products are reduced across lanes in pairs. Only the element-wise multiply–adds on
// x̃ depend on the previous step; the remainder sums do not, so the remainder's recursion is
// one multiply–add.
//
// The coefficient buffer, in packets: G_c (column j, packet p at j·kPc + p), λd (kPx packets),
// λo (kPc, plus one when two remainder rows may form a pair), the remainder rows g_i (kPv
// packets each), then per output c_i (kPx packets) and h_i (kPv packets).
#if defined(EIGEN_VECTORIZE_AVX512) || defined(EIGEN_VECTORIZE_AVX) || defined(EIGEN_VECTORIZE_SSE2)
constexpr bool kHaveSplit = true;
#else
constexpr bool kHaveSplit = false;
#endif

// sum_pair_lanes: [Σ a, Σ b] in an SSE register; widen: that register as the first lanes of a
// packet, the others zero.
#if defined(EIGEN_VECTORIZE_AVX512)
EIGEN_ALWAYS_INLINE __m128d sum_pair_lanes(const Packet& a, const Packet& b) {
  const Packet p =
      _mm512_add_pd(_mm512_mask_unpacklo_pd(a, 0xFF, a, b), _mm512_mask_unpackhi_pd(a, 0xFF, a, b));
  const __m256d zero = _mm256_setzero_pd();
  const __m256d h = _mm256_add_pd(_mm512_mask_extractf64x4_pd(zero, 0xF, p, 0),
                                  _mm512_mask_extractf64x4_pd(zero, 0xF, p, 1));
  return _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd(h, 1));
}
EIGEN_ALWAYS_INLINE Packet widen(__m128d s) { return _mm512_zextpd128_pd512(s); }
#elif defined(EIGEN_VECTORIZE_AVX)
EIGEN_ALWAYS_INLINE __m128d sum_pair_lanes(const Packet& a, const Packet& b) {
  const __m256d h = _mm256_hadd_pd(a, b);
  return _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd(h, 1));
}
EIGEN_ALWAYS_INLINE Packet widen(__m128d s) { return _mm256_zextpd128_pd256(s); }
#elif defined(EIGEN_VECTORIZE_SSE2)
EIGEN_ALWAYS_INLINE __m128d sum_pair_lanes(const Packet& a, const Packet& b) {
  return _mm_add_pd(_mm_unpacklo_pd(a, b), _mm_unpackhi_pd(a, b));
}
EIGEN_ALWAYS_INLINE Packet widen(__m128d s) { return s; }
#endif

// The packets of v = [u; y] for nu = ny = 4.
template <int kPv>
EIGEN_ALWAYS_INLINE void load_inputs(const double* u, const double* y, Packet* v) {
#if defined(EIGEN_VECTORIZE_AVX512)
  static_assert(kPv == 1);
  const __m512d lo = _mm512_zextpd256_pd512(_mm256_loadu_pd(u));
  v[0] = _mm512_mask_insertf64x4(lo, 0xFF, lo, _mm256_loadu_pd(y), 1);
#else
  constexpr int h = kPv / 2;
  for (int p = 0; p < h; ++p) {
    v[p] = Eigen::internal::ploadu<Packet>(u + p * kLanes);
    v[h + p] = Eigen::internal::ploadu<Packet>(y + p * kLanes);
  }
#endif
}

// The shape of the split step for n states: kPc column packets and kNr remainder rows.
struct SplitShape {
  int pc, nr, px, pv, po;  // column packets, remainder rows, state packets, v packets, λo packets
};
constexpr SplitShape split_shape(int n, int nv) {
  const int rem = n % kLanes;
  const int pc = (n >= kLanes && rem <= 2) ? n / kLanes : (n + kLanes - 1) / kLanes;
  const int nr = n - pc * kLanes > 0 ? n - pc * kLanes : 0;
  return {pc, nr, pc + (nr > 0), nv / kLanes, pc + (nr == 2)};
}
// The doubles of the split step's coefficients for nu = ny = 4, nz = nd = 1 (the layout below).
constexpr Index split_coefficients(const SplitShape& s) {
  return Index(kLanes) * (8 * s.pc + s.px + s.po + s.nr * s.pv + 2 * (s.px + s.pv));
}

template <int kN>
EIGEN_ALWAYS_INLINE void split_modal(const double* coef, const double* u, const double* y,
                                     double* r, double* z, double* dh) {
  using namespace Eigen::internal;
  constexpr SplitShape s = split_shape(kN, 8);
  constexpr int kPc = s.pc, kNr = s.nr, kPx = s.px, kPv = s.pv;
  constexpr int kSets = kPc <= 2 ? 4 : 2;
  const double* lam_d = coef + 8 * kPc * kLanes;
  const double* lam_o = lam_d + kPx * kLanes;
  const double* rows = lam_o + s.po * kLanes;
  const double* outs = rows + kNr * kPv * kLanes;
  Packet v[kPv], x[kPx];
  load_inputs<kPv>(u, y, v);
  for (int p = 0; p < kPx; ++p) x[p] = pload<Packet>(r + p * kLanes);
  // G_c v: column j into set j mod kSets, the first of each set a product.
  Packet acc[kSets][kPc];
  auto column = [&](int j, double vj) {
    const Packet b = pset1<Packet>(vj);
    for (int p = 0; p < kPc; ++p) {
      const Packet g = pload<Packet>(coef + (j * kPc + p) * kLanes);
      acc[j % kSets][p] = j < kSets ? pmul(g, b) : pmadd(g, b, acc[j % kSets][p]);
    }
  };
  for (int j = 0; j < 4; ++j) column(j, u[j]);
  for (int j = 0; j < 4; ++j) column(4 + j, y[j]);
  for (int p = 0; p < kPc; ++p) {
    Packet w = acc[0][p];
    for (int q = 1; q < kSets; ++q) w = padd(w, acc[q][p]);
    const Packet t = pmadd(pload<Packet>(lam_d + p * kLanes), x[p], w);
    pstore(r + p * kLanes, pmadd(pload<Packet>(lam_o + p * kLanes), swap_pairs(x[p]), t));
  }
  auto dot_v = [&](const double* h, Packet t) {
    for (int q = 0; q < kPv; ++q) t = pmadd(pload<Packet>(h + q * kLanes), v[q], t);
    return t;
  };
  if constexpr (kNr > 0) {
    const Packet t0 = dot_v(rows, pset1<Packet>(0.0));
    const Packet t1 =
        kNr == 2 ? dot_v(rows + kPv * kLanes, pset1<Packet>(0.0)) : pset1<Packet>(0.0);
    Packet t = pmadd(pload<Packet>(lam_d + kPc * kLanes), x[kPc], widen(sum_pair_lanes(t0, t1)));
    if constexpr (kNr == 2) t = pmadd(pload<Packet>(lam_o + kPc * kLanes), swap_pairs(x[kPc]), t);
    pstore(r + kPc * kLanes, t);
  }
  auto output = [&](int i) {
    const double* c = outs + i * (kPx + kPv) * kLanes;
    Packet t = pmul(pload<Packet>(c), x[0]);
    for (int p = 1; p < kPx; ++p) t = pmadd(pload<Packet>(c + p * kLanes), x[p], t);
    return dot_v(c + kPx * kLanes, t);
  };
  const __m128d o = sum_pair_lanes(output(0), output(1));
  _mm_storel_pd(z, o);
  _mm_storeh_pd(dh, o);
}

template <int kN>
void split_fixed(double* w, const double* u, const double* y) {
  // The split step's offsets are known at compile time: the step reads one pointer.
  constexpr Index state = kHeader + split_coefficients(split_shape(kN, 8));
  constexpr Index out = state + split_shape(kN, 8).px * kLanes;
  split_modal<kN>(w + kHeader, u, y, w + state, w + out, w + out + 1);
}

// The modal kernel for the sizes and the coefficient layout it reads (split: the split step's
// for n states; otherwise the packets of modal_step).
struct ModalChoice {
  StepFn fn = nullptr;
  bool split = false;
  SplitShape shape{};
};

ModalChoice modal_kernel(const StepSizes& d) {
  if (!kHaveSwapPairs || kLanes < 2) return {};
  const Index packets = (d.n + d.nz + d.nd + kLanes - 1) / kLanes;
  if (d.nu == 4 && d.ny == 4 && d.nz == 1 && d.nd == 1) {
    if constexpr (kHaveSplit) {
      switch (d.n) {
        case 7:
          return {&split_fixed<7>, true, split_shape(7, 8)};
        case 8:
          return {&split_fixed<8>, true, split_shape(8, 8)};
        case 9:
          return {&split_fixed<9>, true, split_shape(9, 8)};
        case 10:
          return {&split_fixed<10>, true, split_shape(10, 8)};
        default:
          break;
      }
    } else {
      switch (d.n) {
        case 7:
          return {&modal_fixed<packets_for(7 + 2), 7, 4, 4, 1, 1>};
        case 8:
          return {&modal_fixed<packets_for(8 + 2), 8, 4, 4, 1, 1>};
        case 9:
          return {&modal_fixed<packets_for(9 + 2), 9, 4, 4, 1, 1>};
        case 10:
          return {&modal_fixed<packets_for(10 + 2), 10, 4, 4, 1, 1>};
        default:
          break;
      }
    }
  }
  switch (packets) {
    case 1:
      return {&modal_dynamic<1>};
    case 2:
      return {&modal_dynamic<2>};
    case 3:
      return {&modal_dynamic<3>};
    case 4:
      return {&modal_dynamic<4>};
    default:
      return {};
  }
}

// [n nu ny nz nd state out 0; buf; x̃ (state_rows); ẑ; d̂; 0…] (Eigen aligns the vector to the
// packet size; the header and the padded parts keep every part aligned).
PackedStep modal_buffer(const StepSizes& s, const Matrix& buf, Index state_rows) {
  const Index no = s.outputs();
  const Index outs = (no + kLanes - 1) / kLanes * kLanes;
  const Index state = kHeader + buf.size();
  PackedStep p;
  p.work = Vector::Zero(state + state_rows + outs);
  p.work.head(7) << double(s.n), double(s.nu), double(s.ny), double(s.nz), double(s.nd),
      double(state), double(state + state_rows);
  p.work.segment(kHeader, buf.size()) = buf.reshaped();
  p.state_offset = state;
  p.output_offset = state + state_rows;
  return p;
}

bool pack_modal(const ModalCoefficients& c, PackedStep& out) {
  const StepSizes& s = c.sizes;
  const Index n = s.n, nin = s.inputs(), no = s.outputs();
  if (n + no > kMaxModalRows) return false;
  const ModalChoice kernel = modal_kernel(s);
  // Sizes beyond this instruction set's modal kernels (more than four packets of rows, or no
  // lane permutation): the reference kernel, so that the modal form is available up to
  // kMaxModalRows in every build.
  if (!kernel.fn) return reference_kernels().pack_modal(c, out);
  PackedStep p;
  if (kernel.split) {
    // The layout of split_modal, packet by packet.
    const SplitShape& sh = kernel.shape;
    const Index nc = std::min<Index>(n, sh.pc * kLanes);  // the states in column packets
    Matrix buf =
        Matrix::Zero(kLanes, nin * sh.pc + sh.px + sh.po + sh.nr * sh.pv + no * (sh.px + sh.pv));
    double* at = buf.data();
    for (Index j = 0; j < nin; ++j, at += sh.pc * kLanes)
      for (Index i = 0; i < nc; ++i) at[i] = c.G(i, j);
    for (Index i = 0; i < n; ++i) {
      at[i] = c.lambda_diag(i);
      if (i < 2 * c.pairs) at[sh.px * kLanes + i] = c.lambda_off(i);
    }
    at += (sh.px + sh.po) * kLanes;
    for (Index i = 0; i < sh.nr; ++i, at += sh.pv * kLanes)
      for (Index j = 0; j < nin; ++j) at[j] = c.G(nc + i, j);
    for (Index i = 0; i < no; ++i) {
      for (Index j = 0; j < n; ++j) at[j] = c.C(i, j);
      at += sh.px * kLanes;
      for (Index j = 0; j < nin; ++j) at[j] = c.H(i, j);
      at += sh.pv * kLanes;
    }
    if (buf.size() != split_coefficients(sh)) return false;  // a layout that the kernel misreads
    p = modal_buffer(s, buf, sh.px * kLanes);
    p.kernel = "custom split modal, n = " + std::to_string(n);
  } else {
    // The layout of modal_step: padded columns of ld rows.
    const Index ld = (n + no + kLanes - 1) / kLanes * kLanes;
    Matrix buf = Matrix::Zero(ld, nin + 2 + no + (no * kLanes + ld - 1) / ld);
    buf.topLeftCorner(n, nin) = c.G;
    buf.block(n, 0, no, nin) = c.H;
    for (Index i = 0; i < n; ++i) {
      buf(i, nin) = c.lambda_diag(i);
      if (i < 2 * c.pairs) buf(i, nin + 1) = c.lambda_off(i);
    }
    buf.block(0, nin + 2, n, no) = c.C.transpose();
    for (Index i = 0; i < no; ++i)
      buf.data()[(nin + 2 + no) * ld + i * kLanes + (n + i) % kLanes] = 1.0;
    p = modal_buffer(s, buf, ld);
    p.kernel = "custom modal, " + std::to_string(ld / kLanes) + " packets";
  }
  p.step = kernel.fn;
  out = std::move(p);
  return true;
}

PackedStep pack_dense(const DenseCoefficients& c) {
  const StepSizes& s = c.sizes;
  const StepFn fn = small_gemv_kernel(s);
  if (!fn) return reference_kernels().pack_dense(c);  // Eigen's general product
  const Index rows = c.K.rows(), cols = c.K.cols();
  const Index ld = (rows + kLanes - 1) / kLanes * kLanes;
  PackedStep p;
  p.work = Vector::Zero(kHeader + ld * cols + ld);
  p.work.head(7) << double(s.n), double(s.nu), double(s.ny), double(s.nz), double(s.nd), double(ld),
      double(cols);
  Eigen::Map<Matrix>(p.work.data() + kHeader, ld, cols).topRows(rows) = c.K;
  p.state_offset = kHeader + ld * cols;
  p.output_offset = p.state_offset + s.n;
  p.step = fn;
  p.kernel = "custom dense, " + std::to_string(ld / kLanes) + " packets";
  return p;
}

#if defined(EIGEN_VECTORIZE_AVX512)
constexpr const char* kSetName = "custom (AVX-512)";
#elif defined(EIGEN_VECTORIZE_AVX)
constexpr const char* kSetName = "custom (AVX)";
#elif defined(EIGEN_VECTORIZE_SSE2)
constexpr const char* kSetName = "custom (SSE2)";
#elif defined(EIGEN_VECTORIZE_NEON)
constexpr const char* kSetName = "custom (NEON)";
#else
constexpr const char* kSetName = "custom (scalar packets)";
#endif

}  // namespace

const KernelSet& build_kernels() {
  static const KernelSet set{kSetName, &pack_modal, &pack_dense};
  return set;
}

}  // namespace poise::observer_internal
