// Concurrent evaluation of independent jobs within one MPI rank (the material updates of an
// assembly): threads on the cores a rank owns, next to the ranks that deal.II distributes.
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

namespace meniscus::fem
{
struct ConcurrentJobsReport
{
  /// Summed over the threads: the time each one waited, idle, for the last one to finish [s].
  double idle_thread_seconds = 0.0;
  /// Whether a job asked to stop (returned false): the jobs not yet started were not run.
  bool stopped = false;
};

/// Runs job(k) for the k of `order`, in that order, on `threads` threads (1: in the calling
/// thread). Each thread takes the next job that no thread has taken yet (dynamic scheduling),
/// so that with the longest jobs first the threads finish together (the longest-processing-
/// time rule: within 4/3 of the optimal makespan, Graham 1969). job(k) returns false to stop
/// the jobs not yet started. Jobs must be
/// independent: job(k) and job(l) may run at the same time for k != l. An exception thrown by
/// a job stops the jobs not yet started too, and is rethrown here, after every thread has
/// finished; of several, the one of the job earliest in `order`.
ConcurrentJobsReport run_concurrently(const std::vector<std::size_t> &order, unsigned int threads,
                                      const std::function<bool(std::size_t)> &job);
} // namespace meniscus::fem
