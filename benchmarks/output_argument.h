// The output argument of the benchmark programs.
#pragma once

#include <cstdio>
#include <cstring>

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
} // namespace meniscus::bench
