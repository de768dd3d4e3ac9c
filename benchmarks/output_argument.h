// The command-line arguments shared by the benchmark programs (the output, and grain counts),
// and the writing of their JSON.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "dem/io.h"

namespace meniscus::bench
{
/// True when `arg` can name the output file (or directory). An option in its place, e.g.
/// `--help`, would otherwise become a file of that name after a run of several minutes.
inline bool output_argument_ok(const char *program, const char *arg, const char *usage)
{
  if (arg != nullptr && arg[0] != '\0' && arg[0] != '-')
    return true;
  std::fprintf(stderr, "%s: the first argument must name the output, not '%s'\nusage: %s %s\n", program,
               arg ? arg : "", program, usage);
  return false;
}

/// The grain counts given as argv[first], argv[first + 1], ..., each a whole number >= 2, or
/// `fallback` when none is given. False (with a message naming the argument) on a bad one.
inline bool size_arguments(int argc, char **argv, int first, const std::vector<std::size_t> &fallback,
                           std::vector<std::size_t> &sizes)
{
  sizes.clear();
  for (int k = first; k < argc; ++k)
    {
      char *end = nullptr;
      const unsigned long n = std::strtoul(argv[k], &end, 10);
      if (end == argv[k] || *end != '\0' || n < 2)
        {
          std::fprintf(stderr, "%s: size '%s' is not allowed: a number of grains >= 2\n", argv[0], argv[k]);
          return false;
        }
      sizes.push_back(n);
    }
  if (sizes.empty())
    sizes = fallback;
  return true;
}

/// Writes a benchmark's JSON to `path` atomically (temp file, then rename: an earlier result is
/// never left half overwritten) and says so on stdout.
inline void write_results(const char *path, const io::Json &out)
{
  io::write_file_atomically(path, out.str() + "\n");
  std::printf("wrote %s\n", path);
}
} // namespace meniscus::bench
