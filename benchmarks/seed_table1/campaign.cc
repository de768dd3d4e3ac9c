// The seed paper's 15-run campaign (Table 1, "Simulations" column; Fig. 4, 5): 3 normal stresses
// x 5 water contents in the wall-bounded shear box, and the same 15 runs in the periodic cell
// (simple shear at constant normal stress). Writes OUT/runs.json; plot_table1.py fits, draws and
// reports. Run through `benchmarks/run.sh seed_table1 [--quick]`.
//
// Usage: bench_seed_table1 OUT [--quick] [--jobs N] [--no-periodic] [--water-rule free-water|fixed-share]
//                           [--travel MM] [--window-from F] [--waters W1,W2,...] [--stresses S1,S2,...]
//                           [--wetting contacts|rupture-distance] [--inertial I] [--seed S]
//
// --travel sets the horizontal travel of the upper frame in mm (8 by default, 2.5 quick) and
// --window-from the start of the residual window as a fraction of it (0.625: u in [5, 8] mm).
// --waters (mass fractions, e.g. 0.01 for 1 %) and --stresses (Pa) replace the campaign's
// 5 x 3 grid, e.g. to run a few cases further. --wetting rupture-distance also bridges the
// pairs within reach at wetting (dem::WettingReach), an exploration of z. --inertial sets the
// inertial number of the shear (box and cell; 3e-3 by default), to measure its effect. --seed
// deposits another sample (1 by default; prepare_sample also draws from S + 1, so take seeds
// far apart, e.g. 1001): plot_table1.py pools the campaigns of several samples.
//
// The grain parameters are set once here (and in examples/shear_box/main.prm), never per water
// content: glass (rho_s = 2600 kg/m^3), k_n = 400 N/m (k_n/(sigma <D>) = 1200 at 200 Pa, the
// rigid-grain regime), restitution 0.5, grain and wall friction 0.3, Cundall-Strack tangential
// spring k_t = 2/7 k_n (see README.md for these choices and for why not eq. 2's viscous law),
// water gamma = 0.073 N/m, theta = 0. Water: the paper's global management at all times
// (dem::WaterRule::redistribute); --water-rule free-water gives later bridges only the water
// of broken ones; --water-rule fixed-share gives every later bridge the wetting's share without
// holding the total (an exploration of z).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <string>
#include <vector>

#include "benchmarks/output_argument.h"
#include "benchmarks/parallel_for.h"
#include "benchmarks/seed_table1/box_scene.h"
#include "dem/control.h"
#include "dem/io.h"
#include "dem/program.h"
#include "dem/shear_box.h"

using namespace meniscus;
using namespace meniscus::dem;
using meniscus::bench::parallel_for;

namespace
{
constexpr double rho_s = bench::seed_rho_s;

struct Case
{
  double w, sigma;
};

double seconds_since(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

io::Json micro_json(const BoxMicro &m)
{
  io::Json j;
  j.set("n_grains", static_cast<long>(m.n_grains));
  j.set("D_mean_m", m.d_mean);
  j.set("s", m.s);
  j.set("solid_fraction", m.solid_fraction);
  j.set("coordination", m.coordination);
  j.set("z", m.z);
  j.set("kappa_N_per_m", m.kappa);
  j.set("bond_force_fraction", m.bond_force_fraction);
  j.set("bonds_in_contact", m.bonds_in_contact);
  j.set("c_th_over_tan_phi_Pa", m.c_th_over_tan_phi);
  return j;
}

/// Simple shear of a periodic cell at constant sigma_yy with the same grains and laws.
io::Json periodic_case(const Case &c, std::size_t n_grains, double inertial, double strain,
                       double window_from, std::uint64_t seed, WaterRule water_rule)
{
  const auto t0 = std::chrono::steady_clock::now();
  PeriodicCell cell;
  cell.material   = bench::seed_grain_material();
  cell.water.rule = water_rule;
  Program prog;
  prog.progress = false;
  prog.time_step_factor = 0.3;
  Stage prep;
  prep.kind = StageKind::prepare;
  prep.prepare.n_grains    = n_grains;
  prep.prepare.sizes.d_min = 0.8e-3;
  prep.prepare.sizes.d_max = 2.5e-3;
  prep.prepare.seed        = seed;
  prep.prepare.target_pressure = c.sigma;
  prep.prepare.friction    = 0.3; // as the box's deposition
  prep.local_damping       = 0.2;
  prep.relax.ufr_tolerance = 0.02;
  prep.relax.max_steps     = 200000;
  prog.stages.push_back(prep);
  Control hold; // sigma_yy held, the other normal strains fixed (as under the box's plate)
  hold.stress_driven[1] = true;
  hold.target_stress[1] = -c.sigma;
  if (c.w > 0.0)
    {
      Stage wet;
      wet.kind          = StageKind::water;
      wet.water_content = c.w;
      wet.control       = hold;
      wet.relax.ufr_tolerance = 0.02;
      wet.relax.max_steps     = 10000;
      prog.stages.push_back(wet);
    }
  ProgramRunner runner(cell, prog);
  runner.run();
  const double d_mean = mean_diameter(cell.grains);
  const double rate   = inertial / (d_mean * std::sqrt(rho_s / c.sigma));
  Control shear = hold;
  shear.L(0, 1) = rate; // v_x = rate y
  const auto n = static_cast<std::int64_t>(std::llround(strain / (rate * cell.dt)));
  double sum_tau = 0.0, sum_sig = 0.0;
  std::int64_t count = 0;
  bool nan = false;
  std::vector<double> tau_curve, gamma_curve;
  double acc = 0.0;
  int acc_n = 0;
  for (std::int64_t k = 0; k < n; ++k)
    {
      apply_control(cell, shear);
      cell.run(1);
      const Mat3 s = cell.stress();
      // Soil mechanics: the shear stress resisting v_x = rate y is sigma_xy (tension positive).
      const double tau = s(0, 1);
      nan |= !std::isfinite(tau);
      acc += tau;
      if (++acc_n == 500)
        {
          tau_curve.push_back(acc / acc_n);
          gamma_curve.push_back(cell.strain(0, 1) * 2.0);
          acc = 0.0, acc_n = 0;
        }
      if (k >= window_from * n)
        {
          sum_tau += tau;
          sum_sig += -s(1, 1);
          ++count;
        }
    }
  const io::Json mm = runner.micromechanics();
  io::Json j;
  j.set("w", c.w);
  j.set("sigma_target_Pa", c.sigma);
  j.set("sigma_n_Pa", sum_sig / count);
  j.set("tau_Pa", sum_tau / count);
  j.set("nan_seen", nan);
  j.set("shear_rate_per_s", rate);
  j.set("shear_strain", strain);
  j.set("micro", mm);
  j.set("gamma", gamma_curve);
  j.set("tau_curve_Pa", tau_curve);
  j.set("wall_s", seconds_since(t0));
  return j;
}

/// Comma-separated numbers in [lo, hi]; empty (after a message naming the option, the value and
/// the allowed range) when the text is not such a list.
std::vector<double> number_list(const char *option, const std::string &text, double lo, double hi,
                                const char *unit)
{
  std::vector<double> v;
  std::size_t         at = 0;
  while (at <= text.size())
    {
      const std::size_t comma = std::min(text.find(',', at), text.size());
      const std::string item  = text.substr(at, comma - at);
      char             *end   = nullptr;
      const double      x     = std::strtod(item.c_str(), &end);
      if (item.empty() || *end != '\0' || !(x >= lo && x <= hi))
        {
          std::cerr << "bench_seed_table1: " << option << " '" << text << "': '" << item
                    << "' is not allowed: numbers in [" << lo << ", " << hi << "] " << unit
                    << ", separated by commas\n";
          return {};
        }
      v.push_back(x);
      at = comma + 1;
    }
  return v;
}

/// One number in [lo, hi] into x; false (after a message) otherwise.
bool one_number(const char *option, const std::string &text, double lo, double hi, const char *unit, double &x)
{
  const auto v = number_list(option, text, lo, hi, unit);
  if (v.size() == 1)
    {
      x = v[0];
      return true;
    }
  if (!v.empty())
    std::cerr << "bench_seed_table1: " << option << " '" << text << "' is not allowed: one number in [" << lo
              << ", " << hi << "] " << unit << "\n";
  return false;
}
} // namespace

int main(int argc, char **argv)
{
  const char *usage = "OUT [--quick] [--jobs N] [--no-periodic] [--water-rule free-water|fixed-share]"
                      " [--travel MM] [--window-from F] [--waters W1,W2,...] [--stresses S1,S2,...]"
                      " [--wetting contacts|rupture-distance] [--inertial I] [--seed S]";
  if (!bench::output_argument_ok("bench_seed_table1", argc > 1 ? argv[1] : nullptr, usage))
    return 2;
  const std::string out = argv[1];
  bool quick = false, periodic = true;
  WaterRule water_rule = WaterRule::redistribute;
  WettingReach wetting = WettingReach::contacts;
  int jobs = 2;
  double travel_mm = 0.0, window_from = 0.0; // 0: the mode's default
  double inertial = 3e-3, seed = 1.0;
  std::vector<double> stresses = {200.0, 300.0, 400.0};
  std::vector<double> waters   = {0.0, 0.0001, 0.001, 0.01, 0.025};
  for (int k = 2; k < argc; ++k)
    {
      if (!std::strcmp(argv[k], "--quick"))
        quick = true;
      else if (!std::strcmp(argv[k], "--no-periodic"))
        periodic = false;
      else if (!std::strcmp(argv[k], "--water-rule") && k + 1 < argc)
        {
          const std::string rule = argv[++k];
          if (rule != "free-water" && rule != "redistribute" && rule != "fixed-share")
            {
              std::cerr << "bench_seed_table1: --water-rule '" << rule
                        << "' is not allowed: free-water, redistribute or fixed-share\n";
              return 2;
            }
          water_rule = rule == "redistribute" ? WaterRule::redistribute
                     : rule == "fixed-share"  ? WaterRule::fixed_share
                                              : WaterRule::free_water;
        }
      else if (!std::strcmp(argv[k], "--wetting") && k + 1 < argc)
        {
          const std::string reach = argv[++k];
          if (reach != "contacts" && reach != "rupture-distance")
            {
              std::cerr << "bench_seed_table1: --wetting '" << reach
                        << "' is not allowed: contacts or rupture-distance\n";
              return 2;
            }
          wetting = reach == "contacts" ? WettingReach::contacts : WettingReach::rupture_distance;
        }
      else if (!std::strcmp(argv[k], "--jobs") && k + 1 < argc)
        jobs = std::max(1, std::atoi(argv[++k]));
      else if (!std::strcmp(argv[k], "--travel") && k + 1 < argc)
        {
          if (!one_number("--travel", argv[++k], 0.1, 40.0, "mm", travel_mm))
            return 2;
        }
      else if (!std::strcmp(argv[k], "--inertial") && k + 1 < argc)
        {
          if (!one_number("--inertial", argv[++k], 1e-5, 0.1, "(inertial number)", inertial))
            return 2;
        }
      else if (!std::strcmp(argv[k], "--seed") && k + 1 < argc)
        {
          if (!one_number("--seed", argv[++k], 1.0, 1e9, "(a whole number)", seed))
            return 2;
          if (seed != std::floor(seed))
            {
              std::cerr << "bench_seed_table1: --seed '" << argv[k] << "' is not allowed: a whole number in [1, 1e9]\n";
              return 2;
            }
        }
      else if (!std::strcmp(argv[k], "--window-from") && k + 1 < argc)
        {
          if (!one_number("--window-from", argv[++k], 0.05, 0.95, "(fraction of the travel)", window_from))
            return 2;
        }
      else if (!std::strcmp(argv[k], "--waters") && k + 1 < argc)
        {
          if ((waters = number_list("--waters", argv[++k], 0.0, 0.05, "(mass fraction, pendular range)")).empty())
            return 2;
        }
      else if (!std::strcmp(argv[k], "--stresses") && k + 1 < argc)
        {
          if ((stresses = number_list("--stresses", argv[++k], 10.0, 1e5, "Pa")).empty())
            return 2;
        }
      else
        {
          std::cerr << "bench_seed_table1: unknown argument '" << argv[k] << "'\n";
          return 2;
        }
    }
  std::filesystem::create_directories(out + "/box");
  const auto t_all = std::chrono::steady_clock::now();

  // The sample: the paper's 7307 grains in 40 x 40 mm (H = 22.6 mm at phi = 0.6), or a quick
  // one with the same grains and the same box shape (1500 grains, 23.4 x 23.4 mm).
  ShearTestSpec base = bench::seed_box_spec(quick);
  base.water_rule = water_rule;
  base.wetting    = wetting;
  if (travel_mm > 0.0)
    base.travel = 1e-3 * travel_mm;
  if (window_from > 0.0)
    base.residual_from = window_from;
  base.seed = static_cast<std::uint64_t>(seed);

  // 1. One deposited sample for all 15 runs (the paper wets one sample at several w).
  const auto t_prep = std::chrono::steady_clock::now();
  {
    ShearBox box;
    box.material = base.material;
    box.skin_factor = base.skin_factor;
    prepare_sample(box, base);
    box.save_sample(out + "/sample.txt");
    std::printf("sample: %zu grains, height %.2f mm (nominal %.2f mm), box phi %.3f, %.0f s\n",
                box.grains.size(), 1e3 * box.plate_z,
                1e3 * box.solid_volume() / (0.6 * box.area()), box.solid_fraction(), seconds_since(t_prep));
  }
  const double prep_s = seconds_since(t_prep);
  base.sample_in = out + "/sample.txt";

  // 2. The 15 box runs, `jobs` at a time.
  std::vector<Case> cases;
  for (double w : waters)
    for (double s : stresses)
      cases.push_back({w, s});
  std::vector<io::Json> box_results(cases.size()), periodic_results(cases.size());
  std::mutex print;
  const auto t_box = std::chrono::steady_clock::now();
  parallel_for(cases.size(), jobs, [&](std::size_t k) {
    ShearTestSpec spec = base;
    spec.water_content  = cases[k].w;
    spec.normal_stress  = cases[k].sigma;
    spec.shear_velocity = bench::seed_velocity_for(inertial, cases[k].sigma, spec.zone_half_thickness, 1.65e-3);
    char name[64];
    std::snprintf(name, sizeof name, "/box/w%.4f_s%03.0f", cases[k].w, cases[k].sigma);
    std::filesystem::create_directories(out + name);
    spec.history_csv = out + name + "/history.csv";
    io::Json j;
    try
      {
        const ShearTestResult r = run_shear_test(spec);
        j.set("w", cases[k].w);
        j.set("sigma_target_Pa", cases[k].sigma);
        j.set("sigma_n_Pa", r.normal_stress);
        j.set("sigma_n_on_plane_Pa", r.normal_stress_on_plane);
        j.set("plate_stress_Pa", r.plate_stress);
        j.set("tau_Pa", r.residual_shear_stress);
        j.set("tau_std_Pa", r.residual_shear_stress_std);
        j.set("tau_lower_Pa", r.residual_shear_stress_lower);
        j.set("tau_peak_Pa", r.peak_shear_stress);
        j.set("plate_rise_m", r.plate_rise);
        j.set("shear_velocity_m_per_s", spec.shear_velocity);
        j.set("inertial_number", r.inertial_number);
        j.set("stiffness_number", r.stiffness_number);
        j.set("sample_height_m", r.sample_height);
        j.set("box_solid_fraction", r.box_solid_fraction);
        j.set("nan_seen", r.nan_seen);
        j.set("sample_at_wetting", micro_json(r.sample_at_wetting));
        j.set("sample", micro_json(r.sample_end));
        j.set("shear_zone", micro_json(r.zone_end));
        j.set("history", std::string(name + 1) + "/history.csv");
        j.set("steps", static_cast<long>(r.steps));
        j.set("wall_s", r.wall_s);
        std::lock_guard<std::mutex> lock(print);
        std::printf("box  w = %5.2f %% sigma = %3.0f Pa: tau = %6.1f +- %5.1f Pa, z = %.2f, %.0f s\n",
                    100.0 * cases[k].w, r.normal_stress, r.residual_shear_stress, r.residual_shear_stress_std,
                    r.sample_end.z, r.wall_s);
        std::fflush(stdout);
      }
    catch (const std::exception &e)
      {
        j.set("w", cases[k].w);
        j.set("sigma_target_Pa", cases[k].sigma);
        j.set("error", e.what());
        std::lock_guard<std::mutex> lock(print);
        std::printf("box  w = %5.2f %% sigma = %3.0f Pa: FAILED: %s\n", 100.0 * cases[k].w, cases[k].sigma, e.what());
      }
    box_results[k] = j;
  });
  const double box_s = seconds_since(t_box);

  // 3. The same 15 runs in the periodic cell (no walls, no gravity).
  double periodic_s = 0.0;
  const std::size_t n_periodic = quick ? 500 : 1000;
  if (periodic)
    {
      const auto t_per = std::chrono::steady_clock::now();
      parallel_for(cases.size(), jobs, [&](std::size_t k) {
        io::Json j;
        try
          {
            // Shear strain 1, residual over [0.5, 1]: at 0.3 (until 2026-12-15) the dry cells
            // at 300-400 Pa were still hardening (tau rising by 10-15 % over [0.15, 0.3]).
            j = periodic_case(cases[k], n_periodic, inertial, 1.0, 0.5, 11, water_rule);
          }
        catch (const std::exception &e)
          {
            j.set("w", cases[k].w);
            j.set("sigma_target_Pa", cases[k].sigma);
            j.set("error", e.what());
          }
        std::lock_guard<std::mutex> lock(print);
        std::printf("cell w = %5.2f %% sigma = %3.0f Pa: done\n", 100.0 * cases[k].w, cases[k].sigma);
        std::fflush(stdout);
        periodic_results[k] = j;
      });
      periodic_s = seconds_since(t_per);
    }

  io::Json all;
  all.set("mode", quick ? "quick" : "full");
  all.set("water_rule", water_rule == WaterRule::redistribute ? "redistribute"
                        : water_rule == WaterRule::fixed_share  ? "fixed share"
                                                                : "free water");
  all.set("wetting", wetting == WettingReach::contacts ? "contacts" : "rupture distance");
  all.set("n_grains_box", static_cast<long>(base.n_grains));
  all.set("box_length_m", base.length);
  all.set("box_width_m", base.width);
  all.set("travel_m", base.travel);
  all.set("residual_from", base.residual_from);
  all.set("residual_window", "u in [" + std::to_string(base.residual_from) + " travel, travel]");
  all.set("inertial_number_target", inertial);
  all.set("sample_seed", static_cast<long>(base.seed));
  all.set("n_grains_periodic", static_cast<long>(periodic ? n_periodic : 0));
  all.set("jobs", jobs);
  all.set("preparation_wall_s", prep_s);
  all.set("box_campaign_wall_s", box_s);
  all.set("periodic_campaign_wall_s", periodic_s);
  all.set("total_wall_s", seconds_since(t_all));
  all.set("stress_convention", "tau, sigma_n, c compression/resistance positive (soil mechanics)");
  all.set("box", box_results);
  if (periodic)
    all.set("periodic", periodic_results);
  io::write_file_atomically(out + "/runs.json", all.str(1) + "\n");
  std::printf("campaign: preparation %.0f s, box runs %.0f s, periodic runs %.0f s -> %s/runs.json\n", prep_s,
              box_s, periodic_s, out.c_str());
  return 0;
}
