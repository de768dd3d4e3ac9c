// DEM throughput on the benchmark scene of the DEM issue:
//   N spheres, diameters uniform in [1, 2] mm, 2600 kg/m^3, periodic cube compressed without
//   friction to p = 1 kPa (jammed), then mu = 0.4; k_n = 1e4 N/m, damping from e = 0.5,
//   dt = 0.1 sqrt(m_min/k_n); simple shear L_xy = 1 1/s at constant volume; 10000 timed steps
//   after 2000 of warm-up, repeated 3 times from the warmed-up state (median reported).
//   dry: Cundall-Strack spring k_t = 2/7 k_n.
//   wet: the seed paper's laws (eq. 1-4): viscous Coulomb friction with gamma_t = 0.5 N s/m
//        (Coulomb cap reached above |v_s| ~ mu f_n / gamma_t ~ 2 mm/s at 1 kPa), w = 1 %,
//        gamma = 0.073 N/m, theta = 0.
// Usage: bench_dem_throughput OUT.json [sizes...]   (default sizes 1000 8000)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <string>
#include <vector>

#include "dem/program.h"

using namespace meniscus;
using namespace meniscus::dem;

namespace
{
PeriodicCell prepared(std::size_t n)
{
  PeriodicCell c;
  c.material.normal_stiffness = 1e4;
  c.material.damping_ratio    = law::damping_ratio_from_restitution(0.5);
  Program prog;
  prog.progress = false;
  Stage s;
  s.kind = StageKind::prepare;
  s.prepare.n_grains        = n;
  s.prepare.seed            = 2026;
  s.prepare.target_pressure = 1e3;
  s.prepare.friction        = 0.0;
  s.local_damping           = 0.7;
  s.relax.ufr_tolerance     = 0.05;
  prog.stages.push_back(s);
  ProgramRunner(c, prog).run();
  c.material.friction = 0.4;
  c.local_damping     = 0.0; // the preparation's numerical damping is not part of the scene
  c.L.setZero();
  return c;
}

struct Figures
{
  double particle_steps_per_s, contacts_per_grain, bridges_per_grain, search_s, forces_s, integration_s, wall_s,
    cpu_s;
  std::vector<double> runs; ///< particle-steps/s of each repetition
};

// Processor time of this process [s]: the machines are shared, and wall time then measures
// the neighbours' load as much as ours. The figure of merit uses it; wall time is reported too.
double cpu_seconds()
{
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

Figures shear(PeriodicCell c, bool wet)
{
  if (wet)
    {
      c.material.tangential_law       = TangentialLaw::viscous_coulomb;
      c.material.tangential_viscosity = 0.5;
      c.set_water_content(0.01);
    }
  else
    {
      c.material.tangential_law       = TangentialLaw::cundall_strack;
      c.material.tangential_stiffness = 2.0 / 7.0 * c.material.normal_stiffness;
    }
  c.L.setZero();
  c.L(0, 1) = 1.0;
  c.compute_stiffness = false; // strain-driven: no servo needs it
  c.run(2000);
  // The same 10000 steps three times from the warmed-up state: the figure is the median, so one
  // slow stretch of a shared machine does not set it (every run is in the JSON).
  const PeriodicCell warm = c;
  const int steps = 10000;
  const double n = c.grains.size();
  Figures fig{};
  std::vector<double> rates;
  for (int rep = 0; rep < 3; ++rep)
    {
      c       = warm;
      c.times = PhaseTimes{};
      const auto   t0   = std::chrono::steady_clock::now();
      const double cpu0 = cpu_seconds();
      double contacts = 0, bridges = 0, list_pairs = 0;
      for (int k = 0; k < steps / 100; ++k)
        {
          c.run(100);
          contacts += c.n_contacts();
          list_pairs += c.pairs().size();
          bridges += c.n_bridges();
        }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double cpu  = cpu_seconds() - cpu0;
      rates.push_back(steps * n / cpu);
      if (rep == 0)
        {
          std::printf("#   list pairs per grain %.2f, rebuilds %ld\n", list_pairs / (steps / 100) / n,
                      long(c.n_rebuilds()));
          fig = {0.0, 2 * contacts / (steps / 100) / n, 2 * bridges / (steps / 100) / n, c.times.search,
                 c.times.forces, c.times.integration, wall, cpu, {}};
        }
    }
  fig.runs = rates;
  std::sort(rates.begin(), rates.end());
  fig.particle_steps_per_s = rates[1];
  return fig;
}
} // namespace

int main(int argc, char **argv)
{
  if (argc < 2)
    {
      std::fprintf(stderr, "usage: %s OUT.json [sizes...]\n", argv[0]);
      return 2;
    }
  std::vector<std::size_t> sizes;
  for (int k = 2; k < argc; ++k)
    {
      char *end = nullptr;
      const unsigned long n = std::strtoul(argv[k], &end, 10);
      if (end == argv[k] || *end != '\0' || n < 2)
        {
          std::fprintf(stderr, "%s: size '%s' is not allowed: a number of grains >= 2\n", argv[0], argv[k]);
          return 2;
        }
      sizes.push_back(n);
    }
  if (sizes.empty())
    sizes = {1000, 8000};
  std::vector<io::Json> rows;
  std::printf("%-6s %6s %14s %10s %10s %8s %8s %8s\n", "variant", "N", "p-steps/s", "contacts/g", "bridges/g",
              "search%", "forces%", "integr%");
  for (std::size_t n : sizes)
    {
      const auto t0 = std::chrono::steady_clock::now();
      const PeriodicCell base = prepared(n);
      const double prep = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("# prepared %zu grains in %.1f s: p = %.0f Pa, solid fraction %.3f\n", n, prep,
                  mean_pressure(base.stress()), base.solid_fraction());
      for (bool wet : {false, true})
        {
          const Figures f = shear(base, wet);
          const double tot = f.search_s + f.forces_s + f.integration_s;
          std::printf("%-6s %6zu %14.4g %10.2f %10.2f %8.1f %8.1f %8.1f\n", wet ? "wet" : "dry", n,
                      f.particle_steps_per_s, f.contacts_per_grain, f.bridges_per_grain, 100 * f.search_s / tot,
                      100 * f.forces_s / tot, 100 * f.integration_s / tot);
          io::Json j;
          j.set("variant", wet ? "wet" : "dry");
          j.set("n_grains", static_cast<long>(n));
          j.set("particle_steps_per_s", f.particle_steps_per_s);
          j.set("particle_steps_per_s_runs", f.runs);
          j.set("ns_per_particle_step", 1e9 / f.particle_steps_per_s);
          j.set("contacts_per_grain", f.contacts_per_grain);
          j.set("bridges_per_grain", f.bridges_per_grain);
          io::Json split;
          split.set("search_s", f.search_s);
          split.set("forces_s", f.forces_s);
          split.set("integration_s", f.integration_s);
          j.set("time_split", split);
          j.set("timed_steps", 10000L);
          j.set("wall_s", f.wall_s);
          j.set("cpu_s", f.cpu_s);
          rows.push_back(j);
        }
    }
  io::Json out;
  out.set("benchmark", "dem_throughput");
  out.set("scene", "periodic simple shear L_xy = 1/s, 1000/8000 spheres D in [1,2] mm, p0 = 1 kPa, k_n = 1e4 N/m, e = 0.5, dt = 0.1 sqrt(m_min/k_n); one core");
  out.set("timing", "particle_steps_per_s = median over 3 repetitions of N * steps / processor time of the "
                    "process (one thread); time_split, wall_s, cpu_s of the first repetition");
  out.set("targets", "1000 grains: dry >= 1.5e7, wet >= 1e7 particle-steps/s; no worse per grain at 8000");
  out.set("results", rows);
  io::write_file_atomically(argv[1], out.str() + "\n");
  std::printf("wrote %s\n", argv[1]);
  return 0;
}
