// Output conventions shared by every command: the output directory, summary.json with the
// command, version, git revision, the parameters as parsed, the wall time and key results.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include <string>

#include "dem/io.h"

namespace meniscus::app
{
/// declare_entry with the allowed values appended to the documentation, so that
/// `--print-parameters` shows default, allowed values, units and meaning of every entry.
void declare(dealii::ParameterHandler &prm, const std::string &name, const std::string &default_value,
             const dealii::Patterns::PatternBase &pattern, const std::string &documentation);

/// Declares `output directory` at the top level of a command's parameters.
void declare_output_directory(dealii::ParameterHandler &prm, const std::string &default_dir);
/// Creates the directory; throws dem::InputError naming it if that fails or it is not writable.
std::string prepare_output_directory(const std::string &dir);

/// summary.json: {command, version, git_revision, wall_time_s, parameters, results}.
void write_summary(const std::string &dir, const std::string &command,
                   const dealii::ParameterHandler &prm, double wall_time_s,
                   const io::Json &results);

std::string version_string();
/// `git describe --always --dirty` of the checkout at the last build ("unknown" outside git).
std::string git_revision();
} // namespace meniscus::app
