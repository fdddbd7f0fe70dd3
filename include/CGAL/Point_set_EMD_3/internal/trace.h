// SPDX-License-Identifier: GPL-3.0-or-later
//
// The solvers' optional timing trace on stderr (role: diagnostics, read in
// benchmark/README.md).  Compiled in with -DCGAL_POINT_SET_EMD_3_TRACE_SOLVES; without
// it, the timers never read the clock and trace_solves() prints nothing.
// Internal header: users never include it directly.

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_TRACE_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_TRACE_H

#include <chrono>
#include <cstdarg>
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
    if constexpr (tracing_solves) m_start = std::chrono::steady_clock::now();
  }
  /// Seconds since the construction or the last `restart()`; 0 without the trace.
  double seconds() const
  {
    if constexpr (tracing_solves)
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
    else
      return 0.;
  }

private:
  std::chrono::steady_clock::time_point m_start;
};

/// `std::fprintf(stderr, format, ...)` when the trace is compiled in (the compiler
/// checks the format against the arguments either way).
// clang-format off
#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
inline void trace_solves(const char* format, ...)
// clang-format on
{
  if constexpr (tracing_solves) {
    std::va_list args;
    va_start(args, format);
    std::vfprintf(stderr, format, args);
    va_end(args);
  } else {
    (void)format;
  }
}

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_TRACE_H
