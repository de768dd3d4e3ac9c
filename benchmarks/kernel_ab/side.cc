// One side of the in-process A/B of the DEM kernel (see run.sh): the throughput benchmark's
// scene (benchmarks/dem_throughput.cc), built once per source tree under its own namespace
// (-Dmeniscus=mA or mB) and exposed through C functions named by SIDE.
// The working tree's scene header, by a path relative to this file: its own #include of
// dem/program.h then finds the side's dem/ through -I.
#include "../throughput_scene.h"

using namespace meniscus;
using namespace meniscus::dem;

#define MENISCUS_AB_CAT2(a, b) a##b
#define MENISCUS_AB_CAT(a, b) MENISCUS_AB_CAT2(a, b)

namespace
{
PeriodicCell *warm = nullptr, *current = nullptr;
}

extern "C" void MENISCUS_AB_CAT(setup_, SIDE)(int n, int wet)
{
  const PeriodicCell c = bench::warmed_up_scene(bench::prepared_scene(n), wet != 0);
  warm    = new PeriodicCell(c);
  current = new PeriodicCell(c);
}

extern "C" void MENISCUS_AB_CAT(reset_, SIDE)() { *current = *warm; }
extern "C" void MENISCUS_AB_CAT(run_, SIDE)(int steps) { current->run(steps); }

/// Sum of positions and the shear stress: equal on both sides when the kernels agree bitwise.
extern "C" double MENISCUS_AB_CAT(check_, SIDE)()
{
  double s = 0.0;
  for (const auto &x : current->grains.x)
    s += x.sum();
  return s + current->stress()(0, 1);
}
