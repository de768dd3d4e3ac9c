// In-process A/B of two builds of dem/ (see run.sh): chunks of 1000 steps of each in turn, both
// restarted from their warmed-up states every 10 chunks, CPU time per chunk; prints the median
// and 10-90 % range of B/A and the bitwise check of both trajectories, and writes them as JSON.
// Usage: kernel_ab OUT.json N_GRAINS dry|wet CHUNKS
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "../timing.h"

extern "C"
{
  void   setup_A(int, int);
  void   reset_A();
  void   run_A(int);
  double check_A();
  void   setup_B(int, int);
  void   reset_B();
  void   run_B(int);
  double check_B();
}

using meniscus::bench::cpu_seconds;

int main(int argc, char **argv)
{
  if (argc != 5 || (std::strcmp(argv[3], "dry") && std::strcmp(argv[3], "wet")) || std::atoi(argv[2]) < 2 ||
      std::atoi(argv[4]) < 1)
    {
      std::fprintf(stderr, "usage: %s OUT.json N_GRAINS(>=2) dry|wet CHUNKS(>=1)\n", argv[0]);
      return 2;
    }
  const int n = std::atoi(argv[2]), wet = !std::strcmp(argv[3], "wet"), chunks = std::atoi(argv[4]);
  setup_A(n, wet);
  setup_B(n, wet);
  std::vector<double> r;
  for (int k = 0; k < chunks; ++k)
    {
      if (k % 10 == 0)
        reset_A(), reset_B();
      const double t0 = cpu_seconds();
      run_A(1000);
      const double t1 = cpu_seconds();
      run_B(1000);
      const double t2 = cpu_seconds();
      r.push_back((t2 - t1) / (t1 - t0));
    }
  std::sort(r.begin(), r.end());
  const double med = r[r.size() / 2], q10 = r[r.size() / 10], q90 = r[r.size() * 9 / 10];
  const bool   same = check_A() == check_B();
  std::printf("%s %d grains: time B/A median %.3f (10 %% to 90 %%: %.3f to %.3f), %d chunk pairs; results %s\n",
              argv[3], n, med, q10, q90, chunks, same ? "bitwise equal" : "differ");
  FILE *out = std::fopen(argv[1], "w");
  if (!out)
    {
      std::fprintf(stderr, "%s: cannot write '%s'\n", argv[0], argv[1]);
      return 1;
    }
  std::fprintf(out,
               "{\"variant\": \"%s\", \"n_grains\": %d, \"chunk_pairs\": %d, \"time_ratio_b_over_a\": {\"median\": %.4f, "
               "\"q10\": %.4f, \"q90\": %.4f}, \"bitwise_equal\": %s}\n",
               argv[3], n, chunks, med, q10, q90, same ? "true" : "false");
  std::fclose(out);
}
