// SPDX-License-Identifier: GPL-3.0-or-later
//
// Loops over points for Sequential_tag / Parallel_tag, and progress reporting
// through the `callback` named parameter.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_CONCURRENCY_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_CONCURRENCY_H

#include <CGAL/tags.h>

#include <algorithm>
#include <cstddef>
#include <functional>
#include <type_traits>

#ifdef CGAL_LINKED_WITH_TBB
#  include <tbb/blocked_range.h>
#  include <tbb/parallel_for.h>
#  include <tbb/parallel_invoke.h>
#endif

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

#ifdef CGAL_LINKED_WITH_TBB
constexpr bool tbb_is_available = true;
#else
constexpr bool tbb_is_available = false;
#endif

template <typename ConcurrencyTag>
constexpr bool is_parallel = std::is_convertible<ConcurrencyTag, CGAL::Parallel_tag>::value;

/// Placed at the top of every public function: without TBB, `Parallel_tag` would
/// otherwise fail deep inside CGAL with an obscure message.
#define CGAL_POINT_SET_EMD_3_CHECK_CONCURRENCY_TAG(ConcurrencyTag)                      \
  static_assert(!::CGAL::Point_set_EMD_3::internal::is_parallel<ConcurrencyTag> ||      \
                  ::CGAL::Point_set_EMD_3::internal::tbb_is_available,                  \
                "Point_set_EMD_3: CGAL::Parallel_tag needs TBB. Link the target "       \
                "CGAL::TBB_support (find_package(TBB) and include(CGAL_TBB_support)), " \
                "which defines CGAL_LINKED_WITH_TBB, or use CGAL::Sequential_tag.")

/// Calls `f(i)` for i in [begin, end); in parallel with `Parallel_tag`. Each call
/// must only write data owned by index i, so both tags give identical results.
template <typename ConcurrencyTag, typename F>
void for_each_index(std::size_t begin, std::size_t end, const F& f)
{
#ifdef CGAL_LINKED_WITH_TBB
  if constexpr (is_parallel<ConcurrencyTag>) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, 256),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i)
                          f(i);
                      });
    return;
  }
#endif
  for (std::size_t i = begin; i != end; ++i)
    f(i);
}

/// Progress of a multi-stage computation, reported to the user's callback as a
/// fraction in [0, 1]. A callback that returns false cancels the computation;
/// the callers then return without writing anything.
class Progress
{
public:
  explicit Progress(std::function<bool(double)> callback = {})
    : m_callback(std::move(callback))
  {}

  /// Restricts the following reports to the sub-interval [from, to] of the whole.
  void enter_stage(double from, double to)
  {
    m_from = from;
    m_to = to;
  }

  /// Reports `fraction` of the current stage; returns false once cancelled.
  bool report(double fraction)
  {
    if (m_cancelled)
      return false;
    if (m_callback) {
      // never backwards, also where a stage is run again (coincident points merged)
      m_last = std::max(m_last, m_from + (m_to - m_from) * std::clamp(fraction, 0.0, 1.0));
      if (!m_callback(m_last))
        m_cancelled = true;
    }
    return !m_cancelled;
  }

  bool cancelled() const { return m_cancelled; }

private:
  std::function<bool(double)> m_callback;
  double m_from = 0.0;
  double m_to = 1.0;
  double m_last = 0.0;
  bool m_cancelled = false;
};

/// `for_each_index` over [0, n) in blocks, reporting progress between blocks from
/// the calling thread. Returns false if the callback cancelled.
template <typename ConcurrencyTag, typename F>
bool for_each_index_with_progress(std::size_t n, const F& f, Progress& progress)
{
  const std::size_t block = 16384;
  for (std::size_t b = 0; b < n; b += block) {
    const std::size_t e = (std::min)(n, b + block);
    for_each_index<ConcurrencyTag>(b, e, f);
    if (!progress.report(double(e) / double(n)))
      return false;
  }
  return progress.report(1.0);
}

/// Runs `body(b, e)` over the index range [0, n) in chunks of `grain`, in parallel when
/// `parallel` and TBB is linked.  Each index is handled by one call.
template <class Body>
void for_each_chunk(std::size_t n, std::size_t grain, bool parallel, const Body& body)
{
#ifdef CGAL_LINKED_WITH_TBB
  if (parallel && n > grain) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
    return;
  }
#else
  (void)grain;
  (void)parallel;
#endif
  body(std::size_t(0), n);
}

/// Runs `a` and `b`, concurrently when `concurrent` and TBB is linked.
template <class A, class B>
void run_concurrently(bool concurrent, A&& a, B&& b)
{
#ifdef CGAL_LINKED_WITH_TBB
  if (concurrent) {
    tbb::parallel_invoke(a, b);
    return;
  }
#else
  (void)concurrent;
#endif
  a();
  b();
}

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_CONCURRENCY_H
