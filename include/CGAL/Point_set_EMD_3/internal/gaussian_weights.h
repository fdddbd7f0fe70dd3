// SPDX-License-Identifier: GPL-3.0-or-later
//
// exp(x) for x <= 0 over arrays, for the Gaussian weights of the feature-aware
// normals: there are many of them, and std::exp, one value at a time, costs a visible
// share of emd_smooth_point_set()'s time (measurements: benchmark/README.md, "Gaussian
// weights and the neighbour search"). A loop over an array of them vectorises, and
// runs in its AVX2 + FMA build where the processor has it (cpu_dispatch.h). Internal
// header.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_GAUSSIAN_WEIGHTS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_GAUSSIAN_WEIGHTS_H

#include <CGAL/Point_set_EMD_3/internal/cpu_dispatch.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// exp(x) for x <= 0, within 5e-16 of std::exp (relative); x below -708 gives
/// exp(-708) ≈ 3e-308 instead of a value closer to 0. x = n ln 2 + r with
/// |r| <= ln(2) / 2, exp(r) by its Taylor polynomial of degree 12 (remainder
/// below 1e-16), and 2^n written into the exponent bits. No branch, so that
/// loops over it vectorise.
CGAL_POINT_SET_EMD_3_KERNEL_BODY double exp_nonpositive(double x)
{
  x = x > -708.0 ? x : -708.0;
  const double shifter = 6755399441055744.0; // 1.5 * 2^52: adding it rounds to an integer
  const double t = x * 1.4426950408889634 + shifter; // x / ln 2
  const double n = t - shifter;
  const double r = (x - n * 6.93147180369123816490e-01) - n * 1.90821492927058770002e-10; // ln 2 in two parts
  const double r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  // 1 / j! for j = 2..12, summed by Estrin's scheme
  const double p = ((1.0 + r) + r2 * (0.5 + 0.16666666666666666 * r)) +
                   r4 * ((0.041666666666666664 + 0.008333333333333333 * r) +
                         r2 * (0.001388888888888889 + 1.984126984126984e-04 * r)) +
                   r8 * ((2.48015873015873e-05 + 2.7557319223985893e-06 * r) +
                         r2 * (2.755731922398589e-07 + 2.505210838544172e-08 * r) + r4 * 2.08767569878681e-09);
  std::int64_t tb, sb;
  std::memcpy(&tb, &t, sizeof t);
  std::memcpy(&sb, &shifter, sizeof shifter);
  const std::int64_t bits = (tb - sb + 1023) << 52; // the biased exponent of 2^n
  double scale;
  std::memcpy(&scale, &bits, sizeof bits);
  return p * scale;
}

/// y[a] = exp(x[a]) for a < m, every x[a] <= 0 (y may be x).
CGAL_POINT_SET_EMD_3_KERNEL_BODY void exp_nonpositive_body(const double* x, double* y, std::size_t m)
{
  for (std::size_t a = 0; a < m; ++a)
    y[a] = exp_nonpositive(x[a]);
}

#ifdef CGAL_POINT_SET_EMD_3_CPU_DISPATCH
CGAL_POINT_SET_EMD_3_TARGET_AVX2_FMA inline void exp_nonpositive_avx2(const double* x, double* y, std::size_t m)
{
  exp_nonpositive_body(x, y, m);
}
#endif

/// y[a] = exp(x[a]) for a < m, every x[a] <= 0 (y may be x), in the AVX2 + FMA
/// build where the processor has it.
inline void exp_nonpositive(const double* x, double* y, std::size_t m)
{
#ifdef CGAL_POINT_SET_EMD_3_CPU_DISPATCH
  if (has_avx2_fma()) {
    exp_nonpositive_avx2(x, y, m);
    return;
  }
#endif
  exp_nonpositive_body(x, y, m);
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_GAUSSIAN_WEIGHTS_H
