#include "coupling/app/command.h"

namespace meniscus::app
{
std::vector<Command> all_commands()
{
  return {rve_command(), bvp_command(), shear_box_command()};
}
} // namespace meniscus::app
