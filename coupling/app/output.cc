#include "coupling/app/output.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "dem/types.h"

#ifndef MENISCUS_VERSION
#  define MENISCUS_VERSION "unknown"
#endif

namespace meniscus::app
{
std::string version_string() { return MENISCUS_VERSION; }

void declare(dealii::ParameterHandler &prm, const std::string &name, const std::string &default_value,
             const dealii::Patterns::PatternBase &pattern, const std::string &documentation)
{
  prm.declare_entry(name, default_value, pattern,
                    documentation + " Allowed: " +
                      pattern.description(dealii::Patterns::PatternBase::Text) + ".");
}

void declare_output_directory(dealii::ParameterHandler &prm, const std::string &default_dir)
{
  declare(prm, "output directory", default_dir, dealii::Patterns::DirectoryName(),
                    "Directory for every result of the run (created if missing). Files are "
                    "written atomically: a crash never leaves a truncated file, and earlier "
                    "files of the same name stay intact until the new one is complete.");
}

std::string prepare_output_directory(const std::string &dir)
{
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw dem::InputError("output directory = '" + dir + "' cannot be created: " + ec.message());
  if (::access(dir.c_str(), W_OK) != 0)
    throw dem::InputError("output directory = '" + dir + "' is not writable");
  return dir;
}

void write_summary(const std::string &dir, const std::string &command,
                   const dealii::ParameterHandler &prm, double wall_time_s,
                   const io::Json &results)
{
  std::ostringstream params;
  prm.print_parameters(params, dealii::ParameterHandler::JSON | dealii::ParameterHandler::Short);
  io::Json j;
  j.set("command", command);
  j.set("version", version_string());
  j.set("git_revision", git_revision());
  j.set("wall_time_s", wall_time_s);
  j.set_raw("parameters", params.str());
  j.set("results", results);
  io::write_file_atomically(dir + "/summary.json", j.str() + "\n");
}
} // namespace meniscus::app
