// SPDX-License-Identifier: GPL-3.0-or-later
//
// Run-time choice of an AVX2 + FMA build for the few inner kernels of the solvers
// that gain from it (the sparse row products, the block-Jacobi smoother, the
// single-precision substitutions), in programs compiled for the x86-64 baseline,
// which is what a user's CMake build is unless it sets -march.  Internal header.
//
// A kernel is written once as a body marked CGAL_POINT_SET_EMD_3_KERNEL_BODY (always
// inlined), wrapped by a function marked CGAL_POINT_SET_EMD_3_TARGET_AVX2_FMA that
// only calls the body (the compiler then generates the body for AVX2 + FMA), and
// called through `has_avx2_fma()`.
//
// Off when the program is compiled for AVX2 and FMA already (-mavx2 -mfma, or
// -march=native on such a processor: the body is then that build), with compilers
// other than GCC and Clang (and with clang-cl), on other processors, or when
// CGAL_POINT_SET_EMD_3_NO_CPU_DISPATCH is defined; define it (or not) in every
// translation unit of a program alike, since it changes the definition of inline
// functions.  Results differ in the last bits between the two builds (a fused
// multiply-add rounds once where a multiply then an add round twice); one binary on
// one machine always gives the same results.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_CPU_DISPATCH_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_CPU_DISPATCH_H

#if !defined(CGAL_POINT_SET_EMD_3_NO_CPU_DISPATCH) && (defined(__GNUC__) || defined(__clang__)) && \
  !defined(_MSC_VER) && defined(__x86_64__) && !(defined(__AVX2__) && defined(__FMA__))
#  define CGAL_POINT_SET_EMD_3_CPU_DISPATCH 1
#  define CGAL_POINT_SET_EMD_3_TARGET_AVX2_FMA __attribute__((target("avx2,fma")))
#  define CGAL_POINT_SET_EMD_3_KERNEL_BODY __attribute__((always_inline)) inline
#else
#  define CGAL_POINT_SET_EMD_3_TARGET_AVX2_FMA
#  define CGAL_POINT_SET_EMD_3_KERNEL_BODY inline
#endif

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// True when the AVX2 + FMA build of the kernels is compiled in and this processor
/// runs it (checked once).
inline bool has_avx2_fma()
{
#ifdef CGAL_POINT_SET_EMD_3_CPU_DISPATCH
  static const bool yes = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return yes;
#else
  return false;
#endif
}

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_CPU_DISPATCH_H
