// SPDX-License-Identifier: GPL-3.0-or-later
//
// The solvers' optional timing trace on stderr (role: diagnostics, read in
// benchmark/README.md).  Compiled in with -DCGAL_POINT_SET_EMD_3_TRACE_SOLVES; without
// it, the timers never read the clock and trace_solves() prints nothing.
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_TRACE_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_TRACE_H

#include <chrono>
#include <cstdio>

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

#ifdef CGAL_POINT_SET_EMD_3_TRACE_SOLVES
constexpr bool tracing_solves = true;
#else
constexpr bool tracing_solves = false;
#endif

/// A stopwatch that reads the clock only when the trace is compiled in.
class Trace_timer
{
public:
  Trace_timer() { restart(); }
  void restart()
  {
    if constexpr(tracing_solves) m_start = std::chrono::steady_clock::now();
  }
  /// Seconds since the construction or the last `restart()`; 0 without the trace.
  double seconds() const
  {
    if constexpr(tracing_solves)
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
    else
      return 0.;
  }

private:
  std::chrono::steady_clock::time_point m_start;
};

/// `std::fprintf(stderr, format, args...)` when the trace is compiled in.
template <class... Args>
void trace_solves(const char* format, Args... args)
{
  if constexpr(tracing_solves) {
    if constexpr(sizeof...(Args) == 0)
      std::fputs(format, stderr);
    else
      std::fprintf(stderr, format, args...);
  } else {
    (void)format;
    ((void)args, ...);
  }
}

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_TRACE_H
