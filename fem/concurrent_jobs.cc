#include "fem/concurrent_jobs.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <thread>

namespace meniscus::fem
{
ConcurrentJobsReport run_concurrently(const std::vector<std::size_t> &order, unsigned int threads,
                                      const std::function<bool(std::size_t)> &job)
{
  ConcurrentJobsReport report;
  if (threads <= 1 || order.size() <= 1)
    {
      // The serial path stays the plain loop: no thread is started for one worker.
      for (const std::size_t k : order)
        if (!job(k))
          {
            report.stopped = true;
            break;
          }
      return report;
    }
  using clock = std::chrono::steady_clock;
  std::atomic<std::size_t> next{0};
  std::atomic<bool>        stop{false};
  // One slot per position in `order`: the first exception by position, whatever thread hit it.
  std::vector<std::exception_ptr> errors(order.size());
  const unsigned int              n_threads = static_cast<unsigned int>(std::min<std::size_t>(threads, order.size()));
  std::vector<clock::time_point>  finished(n_threads);
  const auto work = [&](unsigned int t) {
    for (std::size_t i = next.fetch_add(1); i < order.size() && !stop.load(); i = next.fetch_add(1))
      {
        try
          {
            if (!job(order[i]))
              stop = true;
          }
        catch (...)
          {
            errors[i] = std::current_exception();
            stop      = true;
          }
      }
    finished[t] = clock::now();
  };
  {
    std::vector<std::thread> pool;
    pool.reserve(n_threads - 1);
    try
      {
        for (unsigned int t = 1; t < n_threads; ++t)
          pool.emplace_back(work, t);
      }
    catch (...)
      {
        // No thread to be had (std::system_error): stop, join the ones started, and report;
        // a joinable std::thread destroyed unjoined would end the program.
        stop = true;
        for (auto &th : pool)
          th.join();
        throw;
      }
    work(0);
    for (auto &th : pool)
      th.join();
  }
  clock::time_point last = finished[0];
  for (const auto &f : finished)
    last = std::max(last, f);
  for (const auto &f : finished)
    report.idle_thread_seconds += std::chrono::duration<double>(last - f).count();
  report.stopped = stop.load();
  for (const auto &e : errors)
    if (e)
      std::rethrow_exception(e);
  return report;
}
} // namespace meniscus::fem
