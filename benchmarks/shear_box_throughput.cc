// Shear-box throughput on the seed campaign's scene (benchmarks/seed_table1/box_scene.h): the
// paper's 7307 grains deposited under gravity in the 40 x 40 mm box, the dead-weight plate set
// for sigma_n = 300 Pa on the shear plane, then sheared at the campaign's inertial number 3e-3.
//   dry: w = 0;   wet: w = 2.5 % under the redistribution rule (the campaign's largest w).
// Each variant is wetted on a copy of the deposited sample, warmed up by 3000 shear steps and
// then timed over 5000 steps, 3 times from the warmed-up state (median reported; processor
// time of this one-thread process). The figures are those of the campaign's shear phase, which
// is most of its run time.
// Usage: bench_shear_box_throughput OUT.json [--quick] [--skin F] [--near-margin F]
//   --quick: the 1500-grain box; --skin: Verlet skin / <D> (0.15); --near-margin: the near
//   list's margin as a fraction of the skin (0.25; 1e6 visits the whole list every step).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "benchmarks/output_argument.h"
#include "benchmarks/seed_table1/box_scene.h"
#include "benchmarks/timing.h"
#include "dem/io.h"
#include "dem/shear_box.h"

using namespace meniscus;
using namespace meniscus::dem;

namespace
{
constexpr std::int64_t warm_steps = 3000, timed_steps = 5000;
constexpr int          repetitions = 3;
constexpr double       sigma_n = 300.0, inertial = 3e-3;

io::Json run_variant(const char *name, const ShearBox &deposited, const ShearTestSpec &spec, double w)
{
  ShearBox warm = deposited;
  warm.water.rule = WaterRule::redistribute;
  warm.set_water_content(w);
  warm.shear_velocity = bench::seed_velocity_for(inertial, sigma_n, spec.zone_half_thickness, 1.65e-3);
  warm.run(warm_steps);

  const double n = warm.grains.size();
  std::vector<double> rates;
  PhaseTimes first; // the time split of the first repetition
  double list_pairs = 0.0, near_pairs = 0.0, contacts = 0.0, bridges = 0.0;
  std::int64_t rebuilds = 0, near_builds = 0;
  for (int k = 0; k < repetitions; ++k)
    {
      ShearBox b  = warm;
      b.times     = PhaseTimes{};
      const double cpu0 = bench::cpu_seconds();
      double lp = 0.0, np = 0.0, c = 0.0, br = 0.0;
      const std::int64_t rebuilds0 = b.n_rebuilds(), near0 = b.n_near_builds();
      for (std::int64_t s = 0; s < timed_steps; s += 100)
        {
          b.run(100);
          lp += b.pairs().size();
          np += b.n_near_pairs();
          c += b.n_contacts() + b.n_wall_contacts();
          br += b.n_bridges() + b.n_wall_bridges();
        }
      rates.push_back(timed_steps * n / (bench::cpu_seconds() - cpu0));
      if (k == 0)
        {
          first = b.times;
          const double samples = timed_steps / 100;
          list_pairs = 2.0 * lp / samples / n, near_pairs = 2.0 * np / samples / n;
          contacts = 2.0 * c / samples / n, bridges = 2.0 * br / samples / n;
          rebuilds = b.n_rebuilds() - rebuilds0, near_builds = b.n_near_builds() - near0;
        }
    }
  const double rate = bench::median(rates);
  std::printf("%-4s %zu grains: %.3g particle-steps/s (%.1f ns per particle-step); list pair ends per grain %.2f, "
              "near pairs %.2f, contacts %.2f, bridges %.2f per grain; %ld rebuilds, %ld near-list builds in %ld steps; "
              "split search %.2f s, forces %.2f s, integration %.2f s\n",
              name, warm.grains.size(), rate, 1e9 / rate, list_pairs, near_pairs, contacts, bridges, long(rebuilds),
              long(near_builds), long(timed_steps), first.search, first.forces, first.integration);
  io::Json j;
  j.set("variant", std::string(name));
  j.set("water_content", w);
  j.set("n_grains", static_cast<long>(warm.grains.size()));
  j.set("particle_steps_per_s", rate);
  j.set("particle_steps_per_s_runs", rates);
  j.set("ns_per_particle_step", 1e9 / rate);
  j.set("list_pairs_per_grain", list_pairs);
  j.set("near_pairs_per_grain", near_pairs);
  j.set("rebuilds", static_cast<long>(rebuilds));
  j.set("near_list_builds", static_cast<long>(near_builds));
  j.set("timed_steps", static_cast<long>(timed_steps));
  j.set("contacts_per_grain", contacts);
  j.set("bridges_per_grain", bridges);
  io::Json split;
  split.set("search_s", first.search);
  split.set("forces_s", first.forces);
  split.set("integration_s", first.integration);
  j.set("time_split", split);
  return j;
}
} // namespace

int main(int argc, char **argv)
{
  const char *usage = "OUT.json [--quick] [--skin F] [--near-margin F]";
  if (!bench::output_argument_ok("bench_shear_box_throughput", argc > 1 ? argv[1] : nullptr, usage))
    return 2;
  bool quick = false;
  double skin = 0.15, near_margin = 0.25;
  auto number = [&](int &k, double lo, double hi, double &x) {
    char *end = nullptr;
    x = k + 1 < argc ? std::strtod(argv[k + 1], &end) : 0.0;
    if (k + 1 >= argc || end == argv[k + 1] || *end != '\0' || !(x >= lo && x <= hi))
      {
        std::fprintf(stderr, "bench_shear_box_throughput: %s '%s' is not allowed: a number in [%g, %g]\n", argv[k],
                     k + 1 < argc ? argv[k + 1] : "", lo, hi);
        return false;
      }
    ++k;
    return true;
  };
  for (int k = 2; k < argc; ++k)
    {
      if (!std::strcmp(argv[k], "--quick"))
        quick = true;
      else if (!std::strcmp(argv[k], "--skin"))
        {
          if (!number(k, 0.01, 2.0, skin))
            return 2;
        }
      else if (!std::strcmp(argv[k], "--near-margin"))
        {
          if (!number(k, 0.0, 1e6, near_margin))
            return 2;
        }
      else
        {
          std::fprintf(stderr, "bench_shear_box_throughput: unknown argument '%s'\nusage: %s\n", argv[k], usage);
          return 2;
        }
    }
  try
    {
      ShearTestSpec spec = bench::seed_box_spec(quick);
      ShearBox box;
      box.material    = spec.material;
      box.skin_factor = skin;
      box.near_margin_fraction = near_margin;
      prepare_sample(box, spec);
      box.flange = spec.travel + 2.0 * spec.sizes.d_max;
      const double g = -box.gravity.z();
      double m_sample = 0.0;
      for (double m : box.grains.m)
        m_sample += m;
      box.plate_load = sigma_n * box.area() - box.weight_above_split();
      box.plate_mass = std::max(box.plate_load, 0.1 * m_sample * g) / g;
      box.initialize();

      io::Json out;
      out.set("benchmark", std::string("shear_box_throughput"));
      out.set("scene", std::string("seed campaign box (benchmarks/seed_table1/box_scene.h), sigma_n = 300 Pa, "
                                   "I = 3e-3, redistribution water rule; one core"));
      out.set("timing", std::string("median over 3 repetitions of N * 5000 steps / processor time, after 3000 "
                                    "warm-up steps of shear; list pairs, contacts and time split of the first"));
      std::vector<io::Json> results;
      results.push_back(run_variant("dry", box, spec, 0.0));
      results.push_back(run_variant("wet", box, spec, 0.025));
      out.set("skin_factor", skin);
      out.set("near_margin_fraction", near_margin);
      out.set("results", results);
      bench::write_results(argv[1], out);
    }
  catch (const std::exception &e)
    {
      std::fprintf(stderr, "bench_shear_box_throughput: %s\n", e.what());
      return 1;
    }
  return 0;
}
