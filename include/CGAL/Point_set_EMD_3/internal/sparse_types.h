// SPDX-License-Identifier: GPL-3.0-or-later
//
// The sparse and dense matrix types of the solvers, and non-owning views of compressed
// sparse arrays (role: the types every solver file shares).
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_SPARSE_TYPES_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_SPARSE_TYPES_H

#include <CGAL/assertions.h>
#include <CGAL/Point_set_EMD_3/internal/huge_pages.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <cstddef>
#include <vector>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

typedef Eigen::SparseMatrix<double, Eigen::ColMajor, int> SpMat;
typedef Eigen::SparseMatrix<double, Eigen::RowMajor, int> Sp_row_matrix;
/// n x r block of vectors, row-major so that one sparse row meets all r columns at once.
typedef Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Row_block;

/// `target = value` without a copy: Eigen 3.4's SparseMatrix has no move operations, so
/// assigning a temporary copies its arrays into fresh memory, whose page faults are
/// expensive (measurements: benchmark/README.md, "2026-12-17, 2e1e619 (solvers
/// unchanged): today's table, the scaling run, and more measured dead ends").
template <class Sparse>
void assign_by_swap(Sparse& target, Sparse&& value)
{
  target.swap(value);
}

/// The arrays of a compressed row-major sparse matrix, not owned.  A compressed
/// column-major A has the arrays of Aᵀ in row-major storage, so its transpose can be
/// multiplied without a copy (`transposed_csr()`), which saves the time and the page
/// faults of a copy of L (measurements: benchmark/README.md, "The cost of a copy of L").
struct Csr_view
{
  Eigen::Index rows = 0;
  const int* ptr = nullptr;
  const int* idx = nullptr;
  const double* val = nullptr;
};

inline Csr_view csr(const Sp_row_matrix& M)
{
  CGAL_assertion(M.isCompressed());
  return Csr_view{M.rows(), M.outerIndexPtr(), M.innerIndexPtr(), M.valuePtr()};
}

inline Csr_view transposed_csr(const Eigen::SparseMatrix<double, Eigen::ColMajor, int>& A)
{
  CGAL_assertion(A.isCompressed());
  return Csr_view{A.cols(), A.outerIndexPtr(), A.innerIndexPtr(), A.valuePtr()};
}

/// B (`rows` x `cols`) gets the arrays of A transposed, in memory from
/// `allocate_compressed()`: B = A in the other storage order, or B = Aᵀ in the same.
/// Every inner list comes out sorted, as from Eigen's conversions.
template <class Target, class Source>
void fill_with_transposed_arrays(const Source& A, Target& B, Eigen::Index rows, Eigen::Index cols)
{
  CGAL_precondition(static_cast<const void*>(&A) != static_cast<const void*>(&B)); // B is reallocated first
  Source compressed;
  const Source* a = &A;
  if (!A.isCompressed()) {
    compressed = A;
    compressed.makeCompressed();
    a = &compressed;
  }
  const Eigen::Index outer = a->outerSize(), inner = a->innerSize(), nnz = a->nonZeros();
  const auto* ptr = a->outerIndexPtr();
  const auto* idx = a->innerIndexPtr();
  const auto* val = a->valuePtr();
  allocate_compressed(B, rows, cols, nnz);
  auto* bptr = B.outerIndexPtr();
  auto* bidx = B.innerIndexPtr();
  auto* bval = B.valuePtr();
  std::vector<typename Target::StorageIndex> next(std::size_t(inner) + 1, 0);
  for (Eigen::Index p = 0; p < nnz; ++p)
    ++next[std::size_t(idx[p]) + 1];
  for (Eigen::Index j = 0; j < inner; ++j)
    next[std::size_t(j) + 1] += next[std::size_t(j)];
  for (Eigen::Index j = 0; j <= inner; ++j)
    bptr[j] = next[std::size_t(j)];
  for (Eigen::Index i = 0; i < outer; ++i) // increasing i: every inner list comes out sorted
    for (auto p = ptr[i]; p < ptr[i + 1]; ++p) {
      const auto q = next[std::size_t(idx[p])]++;
      bidx[q] = typename Target::StorageIndex(i);
      bval[q] = val[p];
    }
}

/// B = A with the other storage order (row-major from column-major or the reverse).
template <class Target, class Source>
void convert_storage_order(const Source& A, Target& B)
{
  static_assert(int(Target::IsRowMajor) != int(Source::IsRowMajor), "the storage orders must differ");
  fill_with_transposed_arrays(A, B, A.rows(), A.cols());
}

/// B = Aᵀ, both with the same storage order.
template <class Target, class Source>
void transpose_matrix(const Source& A, Target& B)
{
  static_assert(int(Target::IsRowMajor) == int(Source::IsRowMajor), "the storage orders must agree");
  fill_with_transposed_arrays(A, B, A.cols(), A.rows());
}

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_SPARSE_TYPES_H
