// SPDX-License-Identifier: GPL-3.0-or-later
//
// Transparent huge pages for the package's largest arrays.  The first write into a
// fresh 4 KiB page is a page fault; in a virtual machine each one is a round trip to
// the hypervisor, and memory written with 2 MiB pages costs far less per MB.  glibc
// maps every allocation above 32 MiB afresh and unmaps it when freed, so at a million
// points every pass of `emd_smooth_point_set` faults its neighbour lists, frames and
// matrices in again, a large part of the run's time.  With transparent huge pages in
// the `madvise` mode, only memory advised with MADV_HUGEPAGE gets huge pages; in the
// `always` mode the advice changes nothing, in `never` it is ignored.  The advice is a
// hint: values and results do not change, and only whole 2 MiB pages inside arrays
// that are written entirely are advised.  (With THP `defrag` set to `madvise`, a fault
// in advised memory may compact memory first; the measurements counted no such stall.)
// Measurements: benchmark/README.md, "Page faults and huge pages".
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_HUGE_PAGES_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_HUGE_PAGES_H

#include <CGAL/assertions.h>

#include <Eigen/SparseCore>

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#  include <sys/mman.h>
#endif

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// Arrays smaller than this are left alone: they hold at most one whole huge page, and
/// glibc often serves them from heap memory that is already mapped.  (Arrays between
/// this and glibc's 32 MiB mmap threshold may also come from reused heap memory; the
/// advice then concerns pages that may be mapped already, which is harmless.)
constexpr std::size_t huge_page_min_bytes = std::size_t(4) << 20;

/// Asks the kernel to back the whole 2 MiB pages inside [p, p + bytes) with huge pages.
/// Call it after allocating and before writing.
inline void advise_huge_pages(const void* p, std::size_t bytes)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t huge = std::uintptr_t(2) << 20;
  if (p == nullptr || bytes < huge_page_min_bytes)
    return;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(p) + huge - 1) & ~(huge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(huge - 1);
  if (end > begin)
    (void)::madvise(reinterpret_cast<void*>(begin), std::size_t(end - begin), MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

/// `v.assign(n, value)`, into fresh memory advised for huge pages when `v` has to grow.
template <class T>
void assign_on_huge_pages(std::vector<T>& v, std::size_t n, const T& value = T())
{
  if (v.capacity() < n) {
    std::vector<T>().swap(v);
    v.reserve(n);
    advise_huge_pages(v.data(), n * sizeof(T));
  }
  v.assign(n, value);
}

/// Resizes the dense matrix `M` to `rows` x `cols` (uninitialised, as Eigen's
/// `resize()`); fresh memory is advised for huge pages before anything writes to it.
template <class Dense>
void resize_on_huge_pages(Dense& M, Eigen::Index rows, Eigen::Index cols)
{
  if (M.rows() == rows && M.cols() == cols)
    return;
  M.resize(rows, cols);
  advise_huge_pages(M.data(), std::size_t(M.size()) * sizeof(typename Dense::Scalar));
}

/// `resize_on_huge_pages()`, then zero.
template <class Dense>
void set_zero_on_huge_pages(Dense& M, Eigen::Index rows, Eigen::Index cols)
{
  resize_on_huge_pages(M, rows, cols);
  M.setZero();
}

/// A compressed `rows` x `cols` sparse matrix with room for `nnz` entries: the outer
/// index array is zero, the inner index and value arrays are uninitialised (the caller
/// fills all three) and advised for huge pages.
template <class Sparse>
void allocate_compressed(Sparse& M, Eigen::Index rows, Eigen::Index cols, Eigen::Index nnz)
{
  M.resize(rows, cols);
  M.resizeNonZeros(nnz);
  advise_huge_pages(M.valuePtr(), std::size_t(nnz) * sizeof(typename Sparse::Scalar));
  advise_huge_pages(M.innerIndexPtr(), std::size_t(nnz) * sizeof(typename Sparse::StorageIndex));
}

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_HUGE_PAGES_H
