// Timing and order statistics shared by the benchmark programs.
#pragma once

#include <algorithm>
#include <cstddef>
#include <ctime>
#include <vector>

namespace meniscus::bench
{
/// Processor time of this process [s]: the machines are shared, and wall time then measures
/// the neighbours' load as much as ours.
inline double cpu_seconds()
{
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

inline double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

/// The q-quantile of v, nearest rank.
inline double quantile(std::vector<double> v, double q)
{
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1) + 0.5)];
}
} // namespace meniscus::bench
