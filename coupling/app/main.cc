// meniscus: command dispatch, parameter files, exit codes.
//   0 success, 2 bad input (file, parameter, value), 1 failure during the run.
#include <deal.II/base/exceptions.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <filesystem>
#include <iostream>
#include <sstream>

#include "coupling/app/command.h"
#include "coupling/app/output.h"
#include "fem/user_message.h"
#include "dem/types.h"

using namespace meniscus;

namespace
{
constexpr int exit_ok = 0, exit_failure = 1, exit_bad_input = 2;

void print_help(const std::vector<app::Command> &commands)
{
  std::cout << "Meniscus " << app::version_string()
            << " - multiscale FEMxDEM for wet (pendular) granular soils\n\n"
               "Usage:\n"
               "  meniscus <command> FILE.prm|FILE.json   run a command on a parameter file\n"
               "  meniscus <command> --print-parameters   every entry: default, allowed values, units, meaning\n"
               "  meniscus <command> FILE.prm --check     read the file and check every entry, run nothing\n"
               "  meniscus bvp FILE.prm --restart         continue from the latest complete checkpoint\n"
               "  meniscus --help | --version\n\nCommands:\n";
  for (const auto &c : commands)
    std::cout << "  " << c.name << std::string(12 - std::min<std::size_t>(11, c.name.size()), ' ') << c.summary << '\n';
  std::cout << "\nExit codes: 0 success, 1 failure during the run, 2 bad input.\n";
}

using fem::user_message;
} // namespace

int main(int argc, char **argv)
{
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  const bool root = dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0;
  const auto commands = app::all_commands();
  auto fail = [&](int code, const std::string &msg) {
    if (root)
      std::cerr << "meniscus: " << msg << '\n';
    return code;
  };
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")
    {
      if (root)
        print_help(commands);
      return argc < 2 ? exit_bad_input : exit_ok;
    }
  if (std::string(argv[1]) == "--version")
    {
      if (root)
        std::cout << "meniscus " << app::version_string() << " (" << app::git_revision() << ")\n";
      return exit_ok;
    }
  const app::Command *cmd = nullptr;
  for (const auto &c : commands)
    if (c.name == argv[1])
      cmd = &c;
  if (!cmd)
    {
      std::string known;
      for (const auto &c : commands)
        known += (known.empty() ? "" : ", ") + c.name;
      return fail(exit_bad_input, std::string("unknown command '") + argv[1] + "'; known commands: " + known);
    }
  if (argc < 3)
    return fail(exit_bad_input, "'" + cmd->name + "' needs a parameter file or --print-parameters");

  app::RunContext ctx;
  ctx.argc = argc;
  ctx.argv = argv;
  std::string file;
  bool print = false, check = false;
  for (int k = 2; k < argc; ++k)
    {
      const std::string a = argv[k];
      if (a == "--print-parameters")
        print = true;
      else if (a == "--check")
        check = true;
      else if (a == "--restart")
        ctx.restart = true;
      else if (!a.empty() && a[0] == '-')
        return fail(exit_bad_input, "unknown option '" + a + "' for '" + cmd->name + "'");
      else if (file.empty())
        file = a;
      else
        return fail(exit_bad_input, "more than one parameter file given ('" + file + "', '" + a + "')");
    }

  dealii::ParameterHandler prm;
  try
    {
      if (print)
        {
          cmd->declare(prm);
          if (root)
            prm.print_parameters(std::cout, dealii::ParameterHandler::OutputStyle(dealii::ParameterHandler::PRM | dealii::ParameterHandler::KeepDeclarationOrder));
          return exit_ok;
        }
      if (file.empty())
        return fail(exit_bad_input, "'" + cmd->name + "' needs a parameter file");
      if (!std::filesystem::is_regular_file(file))
        return fail(exit_bad_input, "parameter file '" + file + "' does not exist or is not a file");
      const auto ext = std::filesystem::path(file).extension().string();
      if (ext != ".prm" && ext != ".json")
        return fail(exit_bad_input, "parameter file '" + file + "': extension '" + ext +
                                      "' is not allowed (use .prm or .json)");
      if (cmd->pre_parse)
        cmd->pre_parse(file);
      cmd->declare(prm);
      prm.parse_input(file);
      ctx.parameter_file = file;
      // Entry names, their allowed values and the file's syntax, as the run would read them;
      // what a command checks only when it runs (e.g. a function of x) is not covered.
      if (check)
        {
          if (root)
            std::cout << "meniscus " << cmd->name << ": parameter file '" << file << "' reads without error\n";
          return exit_ok;
        }
    }
  catch (const dem::InputError &e)
    {
      return fail(exit_bad_input, e.what());
    }
  catch (const std::exception &e)
    {
      return fail(exit_bad_input, "parameter file '" + file + "': " + user_message(e));
    }

  // An error during the run may be this rank's alone while the others wait in a collective call
  // that never completes (a rank that returned would hang the job in MPI_Finalize): on several
  // ranks, the rank that caught it says so and aborts them all, with the same exit code.
  const auto fail_run = [&](int code, const std::string &msg) {
    const unsigned int n = dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD);
    if (n == 1)
      return fail(code, msg);
    std::cerr << "meniscus (rank " << dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) << " of " << n
              << "): " << msg << std::endl;
    MPI_Abort(MPI_COMM_WORLD, code);
    return code;
  };
  try
    {
      return cmd->run(prm, ctx);
    }
  catch (const dem::InputError &e)
    {
      return fail_run(exit_bad_input, "parameter file '" + file + "': " + e.what());
    }
  catch (const std::exception &e)
    {
      return fail_run(exit_failure, "run failed: " + user_message(e));
    }
}
