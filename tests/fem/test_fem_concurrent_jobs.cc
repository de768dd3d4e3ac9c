// fem::run_concurrently (fem/concurrent_jobs.h), the scheduler of the material updates: every job
// runs exactly once in any thread count, jobs run at the same time, a stop or an exception ends
// the jobs not yet started, and of several exceptions the one earliest in the order comes back.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <numeric>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "fem/concurrent_jobs.h"

using meniscus::fem::run_concurrently;

namespace
{
std::vector<std::size_t> identity(std::size_t n)
{
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  return order;
}
} // namespace

TEST(ConcurrentJobs, EveryJobRunsExactlyOnce)
{
  for (const unsigned int threads : {1u, 2u, 3u, 8u})
    {
      std::vector<std::atomic<int>> runs(1000);
      auto order = identity(runs.size());
      std::reverse(order.begin(), order.end());
      const auto report = run_concurrently(order, threads, [&](std::size_t k) {
        ++runs[k];
        return true;
      });
      EXPECT_FALSE(report.stopped);
      EXPECT_GE(report.idle_thread_seconds, 0.0);
      for (std::size_t k = 0; k < runs.size(); ++k)
        ASSERT_EQ(runs[k].load(), 1) << "job " << k << " with " << threads << " threads";
    }
}

TEST(ConcurrentJobs, OneThreadRunsInOrderInTheCallingThread)
{
  std::vector<std::size_t> seen;
  const auto               caller = std::this_thread::get_id();
  run_concurrently({4, 2, 0, 3, 1}, 1, [&](std::size_t k) {
    EXPECT_EQ(std::this_thread::get_id(), caller);
    seen.push_back(k);
    return true;
  });
  EXPECT_EQ(seen, (std::vector<std::size_t>{4, 2, 0, 3, 1}));
}

TEST(ConcurrentJobs, TwoThreadsRunJobsAtTheSameTime)
{
  // Each job waits (up to 10 s) until both have started: with one thread at a time this fails.
  std::atomic<int>  started{0};
  std::atomic<bool> met{true};
  run_concurrently(identity(2), 2, [&](std::size_t) {
    ++started;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (started.load() < 2 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::yield();
    if (started.load() < 2)
      met = false;
    return true;
  });
  EXPECT_TRUE(met.load());
}

TEST(ConcurrentJobs, AStopEndsTheJobsNotYetStarted)
{
  for (const unsigned int threads : {1u, 2u})
    {
      // Each job but the stopping one takes 1 ms, so that the other thread reaches the stop
      // long before it could run the whole list.
      std::vector<std::atomic<int>> runs_of(1000);
      const auto report = run_concurrently(identity(runs_of.size()), threads, [&](std::size_t k) {
        ++runs_of[k];
        if (k != 10)
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        return k != 10;
      });
      EXPECT_TRUE(report.stopped);
      int runs = 0;
      for (const auto &n : runs_of)
        {
          ASSERT_LE(n.load(), 1);
          runs += n.load();
        }
      // Jobs 0-10 on one thread. On two, the other thread goes on until it sees the stop (how
      // far depends on the scheduling), and a job it had taken but not started then does not
      // run: at least 10.
      EXPECT_EQ(runs_of[10].load(), 1);
      if (threads == 1)
        EXPECT_EQ(runs, 11);
      else
        {
          EXPECT_GE(runs, 10);
          EXPECT_LT(runs, 500); // the stop reached the second thread (all 1000 without it)
        }
    }
}

TEST(ConcurrentJobs, TheExceptionEarliestInTheOrderIsRethrown)
{
  // Two failing jobs; job 7 comes before job 3 in the order, and must be the one reported even
  // if job 3's thread throws first.
  std::vector<std::size_t> order = {7, 3, 0, 1, 2, 4, 5, 6};
  for (const unsigned int threads : {1u, 2u})
    {
      std::atomic<bool> seven_may_throw{threads == 1};
      try
        {
          run_concurrently(order, threads, [&](std::size_t k) -> bool {
            if (k == 3)
              {
                seven_may_throw = true;
                throw std::runtime_error("job 3");
              }
            if (k == 7)
              {
                const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
                while (!seven_may_throw.load() && std::chrono::steady_clock::now() < deadline)
                  std::this_thread::yield();
                throw std::runtime_error("job 7");
              }
            return true;
          });
          FAIL() << "no exception with " << threads << " threads";
        }
      catch (const std::runtime_error &e)
        {
          EXPECT_EQ(std::string(e.what()), "job 7") << threads << " threads";
        }
    }
}
