// The explicit step shared by every DEM scene (periodic cell, shear box): the one place where
// the runtime choice of laws becomes template parameters of a scene's force kernel, so the pair
// loop has no branch on options and a dry scene runs no capillary code.
#pragma once

#include <chrono>
#include <type_traits>

#include "dem/cell.h"

namespace meniscus::dem
{
/// Calls f(law, wet) with std::integral_constant arguments for the material's combination.
template <class F>
void dispatch_laws(const Material &m, F &&f)
{
  using CS = std::integral_constant<TangentialLaw, TangentialLaw::cundall_strack>;
  using VC = std::integral_constant<TangentialLaw, TangentialLaw::viscous_coulomb>;
  if (m.tangential_law == TangentialLaw::cundall_strack)
    m.capillary ? f(CS{}, std::true_type{}) : f(CS{}, std::false_type{});
  else
    m.capillary ? f(VC{}, std::true_type{}) : f(VC{}, std::false_type{});
}

/// One step, timed by phase: neighbour rebuild when needed, forces, integration.
template <class NeedsRebuild, class Rebuild, class Forces, class Integrate>
void timed_step(PhaseTimes &times, const Material &m, NeedsRebuild &&needs_rebuild, Rebuild &&rebuild,
                Forces &&forces, Integrate &&integrate)
{
  using Clock = std::chrono::steady_clock;
  auto since  = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  auto t0     = Clock::now();
  if (needs_rebuild())
    {
      rebuild();
      times.search += since(t0);
      t0 = Clock::now();
    }
  dispatch_laws(m, forces);
  times.forces += since(t0);
  const auto t1 = Clock::now();
  integrate();
  times.integration += since(t1);
}
} // namespace meniscus::dem
