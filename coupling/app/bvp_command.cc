// `meniscus bvp FILE.prm`: placeholder until the finite-element side lands (issue 4).
#include "coupling/app/command.h"
#include "coupling/app/output.h"
#include "dem/types.h"

namespace meniscus::app
{
Command bvp_command()
{
  Command c;
  c.name    = "bvp";
  c.summary = "boundary-value problem (not yet available in this build)";
  c.declare = [](dealii::ParameterHandler &prm) { declare_output_directory(prm, "results/bvp"); };
  c.run     = [](dealii::ParameterHandler &, const RunContext &) -> int {
    throw dem::RunError("the bvp command is not implemented yet");
  };
  return c;
}
} // namespace meniscus::app
