// DEM throughput on the benchmark scene of the DEM issue:
//   N spheres, diameters uniform in [1, 2] mm, 2600 kg/m^3, periodic cube compressed without
//   friction to p = 1 kPa (jammed), then mu = 0.4; k_n = 1e4 N/m, damping from e = 0.5,
//   dt = 0.1 sqrt(m_min/k_n); simple shear L_xy = 1 1/s at constant volume; 10000 timed steps
//   after 2000 of warm-up, repeated 5 times from the warmed-up state (median reported). The
//   repetitions go in rounds that time every scene once, so that the cost per particle-step of
//   the larger cell over the smaller one is a ratio within a round (also reported), and again
//   with the two cells interleaved by 1000-step chunks (see interleaved_ratios).
//   dry: Cundall-Strack spring k_t = 2/7 k_n.
//   wet: the seed paper's laws (eq. 1-4): viscous Coulomb friction with gamma_t = 0.08 N s/m
//        (Coulomb cap reached above |v_s| ~ mu f_n / gamma_t ~ 11 mm/s at 1 kPa), w = 1 %,
//        gamma = 0.073 N/m, theta = 0. This gamma_t keeps the explicit viscous friction stable
//        at this dt: 7 gamma_t dt / m_min = 0.48, below the limit 0.5 of
//        law::viscous_friction_time_step_limit. Until 2026-12-16 it was 0.5 N s/m (3.0): the
//        contacts of the lightest grains chattered at the Coulomb cap, and the wet figures were
//        those of that state.
// Each scene also times its near-pair list (PeriodicCell::near_margin_fraction, the default)
// against the scan of its whole Verlet list, interleaved in the same process.
// Usage: bench_dem_throughput OUT.json [sizes...]   (default sizes 1000 8000)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "benchmarks/output_argument.h"
#include "benchmarks/timing.h"
#include "benchmarks/throughput_scene.h"
#include "dem/program.h"

using namespace meniscus;
using namespace meniscus::dem;
using bench::cpu_seconds;
using bench::median;
using bench::quantile;

namespace
{
struct Figures
{
  double particle_steps_per_s, contacts_per_grain, bridges_per_grain, search_s, forces_s, integration_s, wall_s,
    cpu_s;
  std::vector<double> runs; ///< particle-steps/s of each repetition
};

constexpr int timed_steps = 10000;

/// One timed run of 10000 steps from the warmed-up state; the figures of the first run of a
/// scene are kept for the table (time split, contacts, bridges).
double timed_run(const PeriodicCell &warm, Figures *fig)
{
  PeriodicCell c = warm;
  c.times = PhaseTimes{};
  const auto   t0   = std::chrono::steady_clock::now();
  const double cpu0 = cpu_seconds();
  double contacts = 0, bridges = 0, list_pairs = 0;
  for (int k = 0; k < timed_steps / 100; ++k)
    {
      c.run(100);
      contacts += c.n_contacts();
      list_pairs += c.pairs().size();
      bridges += c.n_bridges();
    }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu  = cpu_seconds() - cpu0;
  const double n    = c.grains.size();
  if (fig)
    {
      const double samples = timed_steps / 100;
      std::printf("#   %zu grains: list pairs per grain %.2f, rebuilds %ld\n", c.grains.size(),
                  list_pairs / samples / n, long(c.n_rebuilds()));
      *fig = {0.0, 2 * contacts / samples / n, 2 * bridges / samples / n, c.times.search, c.times.forces,
              c.times.integration, wall, cpu, {}};
    }
  return timed_steps * n / cpu;
}

/// Median and 10-90 % range of ratios of interleaved chunk pairs, as one JSON record.
io::Json spread(const std::vector<double> &r)
{
  io::Json j;
  j.set("median", median(r));
  j.set("q10", quantile(r, 0.1));
  j.set("q90", quantile(r, 0.9));
  j.set("chunk_pairs", static_cast<long>(r.size()));
  return j;
}

/// The line of the table for such a record: "variant N   what: median (10 % to 90 %)".
void print_spread(bool wet, std::size_t n, const char *what, const std::vector<double> &r)
{
  std::printf("%-6s %6zu   %s: median %.3f (10 %% to 90 %%: %.3f to %.3f)\n", wet ? "wet" : "dry", n, what, median(r),
              quantile(r, 0.1), quantile(r, 0.9));
}

/// Cost per particle-step of `big` over `small` (or of one scene under two settings) with the
/// two cells interleaved finely: chunks of
/// 1000 steps of each in turn (both restarted from their warmed-up states every 10000 steps),
/// so that both see the same state of the shared machine within a second. The rounds above
/// alternate whole 10000-step runs, and the machine's speed changes within one of them (the
/// 8000-grain runs take 6-9 s): their ratios spread from 0.86 to 1.24. Returns the ratio of
/// each chunk pair.
std::vector<double> interleaved_ratios(const PeriodicCell &small_warm, const PeriodicCell &big_warm, int chunks)
{
  constexpr int chunk_steps = 1000;
  PeriodicCell small = small_warm, big = big_warm;
  std::vector<double> r;
  for (int k = 0; k < chunks; ++k)
    {
      if ((k * chunk_steps) % timed_steps == 0)
        small = small_warm, big = big_warm;
      const double t0 = cpu_seconds();
      small.run(chunk_steps);
      const double t1 = cpu_seconds();
      big.run(chunk_steps);
      const double t2 = cpu_seconds();
      r.push_back(((t2 - t1) / big.grains.size()) / ((t1 - t0) / small.grains.size()));
    }
  return r;
}
} // namespace

int main(int argc, char **argv)
{
  if (!bench::output_argument_ok(argv[0], argc > 1 ? argv[1] : nullptr, "OUT.json [sizes...]"))
    return 2;
  std::vector<std::size_t> sizes;
  if (!bench::size_arguments(argc, argv, 2, {1000, 8000}, sizes))
    return 2;
  constexpr int rounds = 5;
  // Every scene is prepared and warmed up first; the timed runs then go in rounds, each
  // round timing every scene once, in alternating order. The comparison of sizes is a ratio
  // within a round, so a slow stretch of the shared machine weighs on both sizes alike.
  struct Scene
  {
    std::size_t         n;
    bool                wet;
    PeriodicCell        warm;
    Figures             fig;
    std::vector<double> rates;
  };
  std::vector<Scene> scenes;
  for (std::size_t n : sizes)
    {
      const auto t0 = std::chrono::steady_clock::now();
      const PeriodicCell base = bench::prepared_scene(n);
      const double prep = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("# prepared %zu grains in %.1f s: p = %.0f Pa, solid fraction %.3f\n", n, prep,
                  mean_pressure(base.stress()), base.solid_fraction());
      for (bool wet : {false, true})
        scenes.push_back({n, wet, bench::warmed_up_scene(base, wet), {}, {}});
    }
  for (int round = 0; round < rounds; ++round)
    for (std::size_t k = 0; k < scenes.size(); ++k)
      {
        Scene &sc = scenes[round % 2 ? scenes.size() - 1 - k : k];
        sc.rates.push_back(timed_run(sc.warm, sc.rates.empty() ? &sc.fig : nullptr));
      }

  std::printf("%-6s %6s %14s %10s %10s %8s %8s %8s\n", "variant", "N", "p-steps/s", "contacts/g", "bridges/g",
              "search%", "forces%", "integr%");
  std::vector<io::Json> rows;
  for (Scene &sc : scenes)
    {
      Figures &f = sc.fig;
      f.runs                 = sc.rates;
      f.particle_steps_per_s = median(sc.rates);
      const double tot = f.search_s + f.forces_s + f.integration_s;
      std::printf("%-6s %6zu %14.4g %10.2f %10.2f %8.1f %8.1f %8.1f\n", sc.wet ? "wet" : "dry", sc.n,
                  f.particle_steps_per_s, f.contacts_per_grain, f.bridges_per_grain, 100 * f.search_s / tot,
                  100 * f.forces_s / tot, 100 * f.integration_s / tot);
      // The near-pair list (PeriodicCell::near_margin_fraction) against the scan of the whole
      // Verlet list (a margin that keeps every pair), in the same process, bitwise the same run.
      PeriodicCell whole_list = sc.warm;
      whole_list.near_margin_fraction = 1e9;
      const std::vector<double> near = interleaved_ratios(whole_list, sc.warm, 10);
      print_spread(sc.wet, sc.n, "near-pair list over the whole-list scan", near);
      // Without friction (every packing's compression) the kernel leaves out the spins, springs
      // and torques: against the full kernel at a friction too small to matter (1e-100, whose
      // tangential forces are below the normal forces' round-off), the same scene otherwise.
      PeriodicCell frictionless = sc.warm, full = sc.warm;
      frictionless.material.friction = 0.0;
      full.material.friction         = 1e-100;
      const std::vector<double> fr = interleaved_ratios(full, frictionless, 10);
      print_spread(sc.wet, sc.n, "frictionless kernel over the full one", fr);
      io::Json j;
      j.set("variant", sc.wet ? "wet" : "dry");
      j.set("frictionless_kernel_cost_over_full", spread(fr));
      j.set("n_grains", static_cast<long>(sc.n));
      j.set("particle_steps_per_s", f.particle_steps_per_s);
      j.set("near_list_cost_over_whole_list", spread(near));
      j.set("particle_steps_per_s_runs", f.runs);
      j.set("ns_per_particle_step", 1e9 / f.particle_steps_per_s);
      j.set("contacts_per_grain", f.contacts_per_grain);
      j.set("bridges_per_grain", f.bridges_per_grain);
      io::Json split;
      split.set("search_s", f.search_s);
      split.set("forces_s", f.forces_s);
      split.set("integration_s", f.integration_s);
      j.set("time_split", split);
      j.set("timed_steps", static_cast<long>(timed_steps));
      j.set("wall_s", f.wall_s);
      j.set("cpu_s", f.cpu_s);
      rows.push_back(j);
    }
  // Cost per particle-step of each larger size over the smallest, round by round.
  const std::size_t smallest = *std::min_element(sizes.begin(), sizes.end());
  std::vector<io::Json> ratios;
  for (const Scene &big : scenes)
    for (const Scene &small : scenes)
      if (small.n == smallest && big.n != small.n && big.wet == small.wet)
        {
          std::vector<double> r;
          for (int k = 0; k < rounds; ++k)
            r.push_back(small.rates[k] / big.rates[k]);
          const double m = median(r);
          std::printf("%-6s cost per particle-step at %zu over %zu: median %.3f (rounds %.3f to %.3f)\n",
                      big.wet ? "wet" : "dry", big.n, small.n, m, *std::min_element(r.begin(), r.end()),
                      *std::max_element(r.begin(), r.end()));
          const std::vector<double> fine = interleaved_ratios(small.warm, big.warm, 20);
          const double fm = median(fine), f10 = quantile(fine, 0.1), f90 = quantile(fine, 0.9);
          std::printf("%-6s   interleaved by 1000-step chunks: median %.3f (10 %% to 90 %%: %.3f to %.3f, %zu chunk pairs)\n",
                      big.wet ? "wet" : "dry", fm, f10, f90, fine.size());
          io::Json j;
          j.set("variant", big.wet ? "wet" : "dry");
          j.set("n_grains", static_cast<long>(big.n));
          j.set("relative_to_n_grains", static_cast<long>(small.n));
          j.set("median", m);
          j.set("rounds", r);
          j.set("interleaved", spread(fine));
          ratios.push_back(j);
        }
  io::Json out;
  out.set("benchmark", "dem_throughput");
  out.set("scene", "periodic simple shear L_xy = 1/s, 1000/8000 spheres D in [1,2] mm, p0 = 1 kPa, k_n = 1e4 N/m, e = 0.5, dt = 0.1 sqrt(m_min/k_n); one core");
  out.set("timing", "particle_steps_per_s = median over " + std::to_string(rounds) +
                      " rounds of N * steps / processor time of the process (one thread), every scene "
                      "timed once per round; time_split, wall_s, cpu_s of the first round");
  out.set("cost_per_particle_step_ratio", ratios);
  out.set("cost_per_particle_step_ratio_note",
          "median: of the 5 rounds' ratios; interleaved: median and 10-90 % range of 20 pairs of "
          "1000-step chunks run in turn (the tighter measurement)");
  out.set("near_list_note",
          "near_list_cost_over_whole_list: time per step with the near-pair list (margin " +
            std::to_string(PeriodicCell{}.near_margin_fraction) +
            " skin, the default) over the same cell scanning its whole Verlet list each step, 10 "
            "pairs of interleaved 1000-step chunks; the two runs are the same bit for bit");
  out.set("frictionless_note",
          "frictionless_kernel_cost_over_full: time per step of the scene at friction 0 (the kernel "
          "without spins, springs and torques) over the same scene at friction 1e-100 (the full "
          "kernel, physically the same), 10 pairs of interleaved 1000-step chunks");
  out.set("targets", "1000 grains: dry >= 1.5e7, wet >= 1e7 particle-steps/s; no worse per grain at 8000");
  out.set("results", rows);
  bench::write_results(argv[1], out);
  return 0;
}
