// Benchmarks' campaigns of independent runs, two (or `jobs`) at a time on this 2-core machine.
#pragma once

#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace meniscus::bench
{
/// Runs f(0), ..., f(n - 1) on `jobs` threads, each taking the next index when it is free. The
/// DEM has no mutable global state, so a run's result does not depend on the thread that
/// computed it. An exception thrown by f stops the others from starting new indices and is
/// rethrown here once all threads have finished.
template <typename F>
void parallel_for(std::size_t n, unsigned jobs, F f)
{
  std::atomic<std::size_t>        next{0};
  std::vector<std::exception_ptr> failure(jobs);
  std::vector<std::thread>        pool;
  for (unsigned t = 0; t < jobs; ++t)
    pool.emplace_back([&, t] {
      try
        {
          for (std::size_t i; (i = next++) < n;)
            f(i);
        }
      catch (...)
        {
          failure[t] = std::current_exception();
          next       = n;
        }
    });
  for (auto &th : pool)
    th.join();
  for (auto &e : failure)
    if (e)
      std::rethrow_exception(e);
}
} // namespace meniscus::bench
