// Command-line front end: every `meniscus <command>` is one Command. A command declares its
// parameters on a deal.II ParameterHandler and runs from the parsed handler.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include <functional>
#include <string>
#include <vector>

namespace meniscus::app
{
/// What every command receives besides its parameters.
struct RunContext
{
  std::string parameter_file; ///< path of the file that was parsed
  bool        restart = false; ///< `--restart` given (bvp)
  int         argc = 0;
  char      **argv = nullptr;
};

struct Command
{
  std::string name;
  std::string summary;
  /// Declares every entry with its default, pattern (allowed values) and documentation.
  std::function<void(dealii::ParameterHandler &)> declare;
  /// Optional first pass on the file for entries that decide what else is declared (number of
  /// stages). Receives the file name; returns nothing, may record state for `declare`.
  std::function<void(const std::string &)> pre_parse;
  /// Runs; returns the exit code (0 success). Throws dem::InputError for bad input (exit 2) and
  /// anything else for a failure during the run (exit 1).
  std::function<int(dealii::ParameterHandler &, const RunContext &)> run;
};

/// Registered in commands.cc; one entry per command.
std::vector<Command> all_commands();

// Factories, each in its own translation unit.
Command rve_command();
Command bvp_command();
Command shear_box_command();
} // namespace meniscus::app
