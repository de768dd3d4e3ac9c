// Fuzz entry points of Meniscus' own readers, shared by the libFuzzer programs (fuzz/*.cc, built
// with clang by fuzz/run.sh) and by the corpus replay test (tests/robustness/, built with the
// normal compiler), so that every input the fuzzer ever found keeps being checked in CI.
//
// Contract of every target: any byte string is either refused with dem::InputError (exit code 2
// in the front end) or accepted as a state that passes the checks below. Anything else (a crash,
// an assertion, undefined behaviour, another exception type) is a bug.
//
// The parameter files of `meniscus rve` are read by deal.II's ParameterHandler: that parser is
// deal.II's, built with gcc and not instrumented, so it is not fuzzed here; what Meniscus parses
// itself from the files a parameter file names is: the cell state, the sphere list, the diameter
// list and the strain path.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "dem/packing.h"
#include "dem/program.h"

namespace meniscus::fuzz
{
[[noreturn]] inline void violated(const char *what)
{
  std::fprintf(stderr, "fuzz target: contract violated: %s\n", what);
  std::abort();
}

/// PeriodicCell::deserialize. An accepted state must serialise to text that reads back to the
/// same text (exact round trip), and must survive initialize() (wrap, lattice reduction, search).
inline int cell_state(const std::uint8_t *data, std::size_t size)
{
  const std::string text(reinterpret_cast<const char *>(data), size);
  dem::PeriodicCell cell;
  try
    {
      cell.deserialize(text, "fuzz");
    }
  catch (const dem::InputError &)
    {
      return 0;
    }
  const std::string once = cell.serialize();
  dem::PeriodicCell again;
  try
    {
      again.deserialize(once, "round trip");
    }
  catch (const dem::InputError &)
    {
      violated("an accepted cell state serialises to text that is refused");
    }
  if (again.serialize() != once)
    violated("cell state round trip is not exact");
  try
    {
      cell.initialize();
    }
  catch (const dem::RunError &)
    {
      // a cell too thin for its grains: refused at start-up with exit code 1, by design
    }
  return 0;
}

/// read_sphere_list. An accepted list has at least 2 grains of finite positive radius and an
/// invertible cell.
inline int sphere_list(const std::uint8_t *data, std::size_t size)
{
  std::istringstream is(std::string(reinterpret_cast<const char *>(data), size));
  dem::PeriodicCell cell;
  try
    {
      dem::read_sphere_list(cell, is, "fuzz", 2600.0);
    }
  catch (const dem::InputError &)
    {
      return 0;
    }
  if (cell.grains.size() < 2)
    violated("sphere list accepted with fewer than 2 grains");
  for (std::size_t i = 0; i < cell.grains.size(); ++i)
    if (!(cell.grains.r[i] > 0.0) || !std::isfinite(cell.grains.inv_m[i]) || !cell.grains.x[i].allFinite())
      violated("sphere list accepted a grain without a finite positive radius and mass");
  if (!std::isfinite(cell.h.determinant()) || cell.h.determinant() == 0.0)
    violated("sphere list accepted a singular cell");
  try
    {
      cell.set_time_step_factor(0.1);
      cell.initialize();
    }
  catch (const dem::RunError &)
    {
    }
  return 0;
}

/// The two plain lists: first byte even = strain path (read_increments), odd = diameter list.
inline int text_lists(const std::uint8_t *data, std::size_t size)
{
  if (size == 0)
    return 0;
  std::istringstream is(std::string(reinterpret_cast<const char *>(data) + 1, size - 1));
  try
    {
      if (data[0] % 2 == 0)
        {
          const auto inc = dem::read_increments(is, "fuzz");
          if (inc.empty())
            violated("strain path accepted without an increment");
          for (const auto &m : inc)
            if (!m.allFinite() || m.cwiseAbs().maxCoeff() > 1.0)
              violated("strain path accepted a non-finite or absurd increment");
        }
      else
        {
          const auto d = dem::read_diameter_list(is, "fuzz");
          if (d.empty())
            violated("diameter list accepted without a diameter");
          for (double v : d)
            if (!(v > 0.0) || !std::isfinite(v))
              violated("diameter list accepted a non-positive or non-finite diameter");
        }
    }
  catch (const dem::InputError &)
    {
    }
  return 0;
}
} // namespace meniscus::fuzz
