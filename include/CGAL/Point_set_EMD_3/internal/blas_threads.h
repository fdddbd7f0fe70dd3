// SPDX-License-Identifier: GPL-3.0-or-later
//
// One BLAS thread while the envelope solves run. Internal header: users never include
// it directly.
//
// CHOLMOD calls the BLAS on every supernode. With a multithreaded OpenBLAS (Debian's
// default libopenblas0-pthread uses one thread per core), the many small coarse
// factorisations and solves of a decomposition wake OpenBLAS's threads for tiny BLAS
// calls. Worse, the two envelopes of a level factorise and solve concurrently (two TBB
// tasks), so that each call asks for every core at once and OpenBLAS's threads compete
// with TBB's: the coarse solves, and the whole decomposition, become much slower
// (measurements: benchmark/README.md, "2026-12-15, 753aa3e: with the BLAS threads a
// user has").

#ifndef CGAL_POINT_SET_EMD_3_INTERNAL_BLAS_THREADS_H
#define CGAL_POINT_SET_EMD_3_INTERNAL_BLAS_THREADS_H

#include <mutex>

#if !defined(CGAL_POINT_SET_EMD_3_KEEP_BLAS_THREADS) && defined(__has_include)
#  if __has_include(<dlfcn.h>)
#    include <dlfcn.h>
#    ifdef RTLD_DEFAULT
#      define CGAL_POINT_SET_EMD_3_CONTROL_BLAS_THREADS 1
#    endif
#  endif
#endif

namespace CGAL {
namespace Point_set_EMD_3 {
namespace internal {

/// \cond SKIP_IN_MANUAL

/// The thread-count functions of OpenBLAS, looked up in the running process once, at
/// first use (they exist only when OpenBLAS is the BLAS that was loaded, with global
/// symbols). nullptr when they are missing, when CGAL_POINT_SET_EMD_3_KEEP_BLAS_THREADS
/// is defined, and for an OpenMP build of OpenBLAS (`openblas_get_parallel() == 2`):
/// there `openblas_set_num_threads` calls `omp_set_num_threads`, which would also change
/// the OpenMP thread count of the calling thread for the program's own OpenMP regions.
struct Openblas_thread_functions
{
  typedef int (*Get)();
  typedef void (*Set)(int);
  Get get = nullptr;
  Set set = nullptr;

  static const Openblas_thread_functions& instance()
  {
    static const Openblas_thread_functions f = look_up();
    return f;
  }

private:
  static Openblas_thread_functions look_up()
  {
    Openblas_thread_functions f;
#ifdef CGAL_POINT_SET_EMD_3_CONTROL_BLAS_THREADS
    f.get = reinterpret_cast<Get>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    f.set = reinterpret_cast<Set>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
    // 0: sequential build, 1: pthreads, 2: OpenMP
    const Get parallel = reinterpret_cast<Get>(dlsym(RTLD_DEFAULT, "openblas_get_parallel"));
    if (f.get == nullptr || f.set == nullptr || parallel == nullptr || parallel() != 1)
      f = Openblas_thread_functions();
#endif
    return f;
  }
};

/// The number of OpenBLAS threads, or 0 if OpenBLAS is not loaded (or not controlled).
inline int openblas_threads()
{
  const Openblas_thread_functions& f = Openblas_thread_functions::instance();
  return f.get != nullptr ? f.get() : 0;
}

/// Sets the number of OpenBLAS threads; returns false if OpenBLAS is not loaded.
inline bool set_openblas_threads(int n)
{
  const Openblas_thread_functions& f = Openblas_thread_functions::instance();
  if (f.set == nullptr)
    return false;
  f.set(n);
  return true;
}

/// While at least one scope is alive in the process, OpenBLAS (pthreads build) uses one
/// thread; the count it had when the first scope began is restored when the last one
/// ends (also when the scope is left by an exception). Scopes may be nested and may
/// live in different threads. A count that the program sets while a scope is alive is
/// overwritten by that restore. Other BLAS libraries are left alone.
class Single_threaded_blas_scope
{
public:
  Single_threaded_blas_scope()
  {
    State& s = state();
    std::lock_guard<std::mutex> lock(s.mutex);
    if (s.depth++ == 0) {
      s.saved = openblas_threads();
      if (s.saved > 1)
        set_openblas_threads(1);
    }
  }
  ~Single_threaded_blas_scope()
  {
    State& s = state();
    std::lock_guard<std::mutex> lock(s.mutex);
    if (--s.depth == 0 && s.saved > 1)
      set_openblas_threads(s.saved);
  }
  Single_threaded_blas_scope(const Single_threaded_blas_scope&) = delete;
  Single_threaded_blas_scope& operator=(const Single_threaded_blas_scope&) = delete;

private:
  struct State
  {
    std::mutex mutex;
    int depth = 0;
    int saved = 0;
  };
  static State& state()
  {
    static State s;
    return s;
  }
};

/// \endcond

} // namespace internal
} // namespace Point_set_EMD_3
} // namespace CGAL

#endif // CGAL_POINT_SET_EMD_3_INTERNAL_BLAS_THREADS_H
