// Helpers shared by the DEM tests.
#pragma once

#include "dem/program.h"

namespace meniscus::dem::testing
{
/// Two (or more) grains in a large periodic box: the box is far bigger than the interaction
/// range, so only the pair under test interacts.
inline PeriodicCell box_with(const std::vector<std::pair<Vec3, double>> &grains, double side = 0.02,
                             double dt_factor = 0.02)
{
  PeriodicCell c;
  c.h = side * Mat3::Identity();
  for (const auto &[x, r] : grains)
    c.grains.add(x, r, c.material.density);
  c.set_time_step_factor(dt_factor);
  return c;
}

/// A small jammed, frictional packing at p = 1 kPa, prepared once per test program (the
/// preparation is itself tested in test_packing.cc).
inline const PeriodicCell &loaded_packing()
{
  static PeriodicCell cell = [] {
    PeriodicCell c;
    Program      prog;
    prog.progress = false;
    Stage s;
    s.kind = StageKind::prepare;
    s.prepare.n_grains = 150;
    s.prepare.seed     = 7;
    s.prepare.target_pressure = 1000.0;
    s.local_damping = 0.7;
    s.relax.ufr_tolerance = 0.02;
    prog.stages.push_back(s);
    ProgramRunner(c, prog).run();
    c.L.setZero();
    c.run(1);
    return c;
  }();
  return cell;
}
} // namespace meniscus::dem::testing
