// Speed against error of the cell test: simple shear at constant normal stress, dry and wet.
//
// Scene (the RVE examples' simple shear): diameters uniform in [0.8, 2.5] mm, 2600 kg/m^3,
// normal stress sigma_yy = 300 Pa held by the servo, L_xy driven, grain friction 0.4,
// Cundall-Strack k_t = 2/7 k_n, e = 0.5, shear strain 0.3 (as the examples); wet: w = 1 %, gamma = 0.073 N/m.
//
// Knobs, each swept with the others at their reference value:
//   inertial number I (sets the shear rate), time-step factor, stiffness number k_n/(p <D>).
// The reference is the finest value of every knob, on the same packing (seed), so that the
// error of a setting is the numerical error of that knob alone. Particles per cell is a
// different kind of knob: a smaller cell is a different sample, so its error is measured
// against the largest cell. Every setting is the mean of three packings, and the noise floor
// (the default setting on three other packings) shows which errors are resolved at all.
//
// Errors (relative): L2 over the tau(gamma) curve sampled every 0.0025 of shear strain,
//   e_L2 = sqrt(mean (tau - tau_ref)^2) / mean |tau_ref|;
// peak (the largest tau of the curve smoothed over 0.0125 of shear strain, 5 samples, so that one
// sample's fluctuation is not the peak) and residual (mean tau over gamma in [0.2, 0.3]).
//
// Usage: bench_speed_vs_error OUT.json [--quick] [--jobs N] [--only KNOB,KNOB...]
//   --jobs N: N threads, 2 by default (each cell test is timed on its own, two at a time on this
//   2-core machine); --only: those rows and the rows they are measured against (every curve is
//   deterministic, so a row's figures are those it has in the whole study)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "benchmarks/parallel_for.h"
#include "dem/program.h"

using namespace meniscus;
using namespace meniscus::dem;
using meniscus::bench::parallel_for;

namespace
{
constexpr double sigma_n   = 300.0;  // [Pa]
constexpr double d_min     = 0.8e-3; // [m]
constexpr double d_max     = 2.5e-3; // [m]
constexpr double density   = 2600.0; // [kg/m^3]
constexpr double gamma_end = 0.30;   // shear strain at the end of the test [-]
constexpr double gamma_residual = 0.20; // the residual window is [gamma_residual, gamma_end] [-]
constexpr double d_gamma   = 0.0025; // sampling of the curve [-]

struct Setting
{
  std::size_t   n_grains        = 400;
  double        inertial_number = 2e-3;
  double        dt_factor       = 0.3; // 0.1 until 2026-12-21 (row default+time_step_factor)
  double        stiffness_number = 2e3;
  std::uint64_t seed            = 1;
  bool          wet             = false;
};

struct Curve
{
  std::vector<double> tau; // [Pa] at gamma = k d_gamma, k = 1..
  double wall_s = 0.0;
  double peak() const
  {
    double best = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 2; k + 2 < tau.size(); ++k)
      best = std::max(best, (tau[k - 2] + tau[k - 1] + tau[k] + tau[k + 1] + tau[k + 2]) / 5.0);
    return best;
  }
  double residual() const
  {
    double s = 0.0;
    int    n = 0;
    for (std::size_t k = 0; k < tau.size(); ++k)
      if ((k + 1) * d_gamma >= gamma_residual - 1e-12)
        s += tau[k], ++n;
    return s / n;
  }
};

double mean_d() { return 0.5 * (d_min + d_max); } // number mean of the uniform distribution

std::tuple<std::size_t, double, double, double, std::uint64_t, bool> key(const Setting &s)
{
  return {s.n_grains, s.inertial_number, s.dt_factor, s.stiffness_number, s.seed, s.wet};
}

// A prepared packing for (n, stiffness number, seed); preparation is not part of the cost of a
// test (a packing library is built once and reused by every Gauss point).
PeriodicCell prepare(const Setting &s)
{
  PeriodicCell c;
  c.material.normal_stiffness     = s.stiffness_number * sigma_n * mean_d();
  c.material.tangential_stiffness = 2.0 / 7.0 * c.material.normal_stiffness;
  c.material.damping_ratio        = law::damping_ratio_from_restitution(0.5);
  c.material.density              = density;
  PrepareSpec spec;
  spec.n_grains        = s.n_grains;
  spec.sizes.d_min     = d_min;
  spec.sizes.d_max     = d_max;
  spec.seed            = s.seed;
  spec.target_pressure = sigma_n;
  spec.friction        = 0.4;
  run_preparation(c, spec, 0.7);
  c.material.friction = 0.4;
  c.local_damping     = 0.0;
  c.L.setZero();
  c.grains.clear_motion();
  return c;
}

Curve shear(PeriodicCell c, const Setting &s)
{
  c.set_time_step_factor(s.dt_factor);
  if (s.wet)
    c.set_water_content(0.01);
  // I = gamma_dot <D> sqrt(rho / p): the shear rate of this inertial number at 300 Pa.
  const double rate = s.inertial_number / (mean_d() * std::sqrt(density / sigma_n));
  Control ctl;
  ctl.L(0, 1)             = rate;
  ctl.stress_driven[1]    = true;
  ctl.target_stress[1]    = -sigma_n;
  ctl.max_rate            = 10.0 * rate;
  Curve out;
  const auto t0 = std::chrono::steady_clock::now();
  double gamma = 0.0, next = d_gamma;
  while (gamma < gamma_end - 1e-12)
    {
      apply_control(c, ctl);
      c.run(1);
      gamma += rate * c.dt;
      if (gamma >= next - 1e-15)
        {
          const Mat3 sg = c.stress();
          out.tau.push_back(0.5 * (sg(0, 1) + sg(1, 0)));
          if (!std::isfinite(out.tau.back()))
            throw RunError("shear stress is not finite");
          next += d_gamma;
        }
    }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

// One setting = the mean curve of three packings (seeds base, base+1, base+2): a cell of a few
// hundred grains is chaotic, and a single curve's sample-to-sample scatter (20-40 % in L2) would
// hide every numerical error. wall_s is the mean cost of one cell test.
constexpr int n_packings = 3;

// Every cell test of the study, computed once: the packings first, then the tests, each on
// `jobs` threads; rows are then assembled from the finished curves.
class Runs
{
public:
  void request(Setting s, std::uint64_t base_seed)
  {
    for (int k = 0; k < n_packings; ++k)
      {
        s.seed = base_seed + k;
        tests_.emplace(key(s), std::make_pair(s, Curve{}));
        packings_.emplace(key(packing_of(s)), std::make_pair(packing_of(s), PeriodicCell{}));
      }
  }
  void run(unsigned jobs)
  {
    auto packing_list = pointers(packings_);
    std::printf("preparing %zu packings, then %zu cell tests, on %u threads\n", packing_list.size(), tests_.size(),
                jobs);
    std::fflush(stdout);
    parallel_for(packing_list.size(), jobs, [&](std::size_t i) {
      packing_list[i]->second = prepare(packing_list[i]->first);
    });
    auto test_list = pointers(tests_);
    parallel_for(test_list.size(), jobs, [&](std::size_t i) {
      const Setting &s = test_list[i]->first;
      test_list[i]->second = shear(packings_.at(key(packing_of(s))).second, s);
    });
  }
  Curve ensemble(Setting s, std::uint64_t base_seed) const
  {
    Curve mean;
    for (int k = 0; k < n_packings; ++k)
      {
        s.seed = base_seed + k;
        const Curve &c = tests_.at(key(s)).second;
        if (mean.tau.empty())
          mean.tau.assign(c.tau.size(), 0.0);
        for (std::size_t q = 0; q < std::min(c.tau.size(), mean.tau.size()); ++q)
          mean.tau[q] += c.tau[q] / n_packings;
        mean.wall_s += c.wall_s / n_packings;
      }
    return mean;
  }

private:
  // What a packing depends on: cell size, stiffness, seed (not the test's rate, step or water).
  static Setting packing_of(Setting s)
  {
    s.inertial_number = s.dt_factor = 0.0;
    s.wet = false;
    return s;
  }
  template <typename Map>
  static std::vector<typename Map::mapped_type *> pointers(Map &m)
  {
    std::vector<typename Map::mapped_type *> v;
    for (auto &kv : m)
      v.push_back(&kv.second);
    return v;
  }

  using Key = decltype(key(Setting{}));
  std::map<Key, std::pair<Setting, Curve>>        tests_;
  std::map<Key, std::pair<Setting, PeriodicCell>> packings_;
};

struct Errors
{
  double l2, peak, residual;
};

Errors errors(const Curve &c, const Curve &ref)
{
  const std::size_t n = std::min(c.tau.size(), ref.tau.size());
  double se = 0.0, sr = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    {
      se += (c.tau[k] - ref.tau[k]) * (c.tau[k] - ref.tau[k]);
      sr += std::abs(ref.tau[k]);
    }
  return {std::sqrt(se / n) / (sr / n), std::abs(c.peak() / ref.peak() - 1.0),
          std::abs(c.residual() / ref.residual() - 1.0)};
}

io::Json row(const std::string &problem, const std::string &knob, double value, bool is_default,
             const Curve &c, const Errors &e)
{
  io::Json j;
  j.set("problem", problem);
  j.set("knob", knob);
  j.set("value", value);
  j.set("default", is_default);
  j.set("wall_s", c.wall_s);
  j.set("error", e.l2);
  j.set("error_peak", e.peak);
  j.set("error_residual", e.residual);
  j.set("peak_tau_Pa", c.peak());
  j.set("residual_tau_Pa", c.residual());
  j.set("tau_Pa", c.tau);
  return j;
}
} // namespace

int main(int argc, char **argv)
{
  bool        quick = false;
  unsigned    jobs  = 2;
  std::string out_path, only;
  bool        usage_error = false;
  for (int a = 1; a < argc; ++a)
    if (std::strcmp(argv[a], "--quick") == 0)
      quick = true;
    else if (std::strcmp(argv[a], "--jobs") == 0 && a + 1 < argc && std::atoi(argv[a + 1]) > 0)
      jobs = unsigned(std::atoi(argv[++a]));
    else if (std::strcmp(argv[a], "--only") == 0 && a + 1 < argc)
      only = "," + std::string(argv[++a]) + ",";
    else if (out_path.empty() && argv[a][0] != '-')
      out_path = argv[a];
    else
      usage_error = true;
  if (usage_error || out_path.empty())
    {
      std::fprintf(stderr, "usage: %s OUT.json [--quick] [--jobs N>0] [--only KNOB,KNOB...]\n", argv[0]);
      return 2;
    }
  // Defaults (those of examples/rve/simple_shear_*.prm) and the reference of each knob.
  const Setting def;
  Setting ref = def;
  // The reference is the finest setting this 2-core machine affords for the whole study (56 s
  // dry, 80 s wet per cell test to gamma = 0.3, 2026-12-21; --quick: the default itself); the
  // sweeps show how the error falls toward it, and the refinement rows (each knob one notch
  // finer than the reference, the others at it) how far the reference itself is from converged.
  ref.inertial_number  = quick ? def.inertial_number : 1e-3;
  ref.dt_factor        = quick ? def.dt_factor : 0.05;
  ref.stiffness_number = quick ? def.stiffness_number : 4e3;
  const std::vector<double> rates  = quick ? std::vector<double>{8e-3} : std::vector<double>{1.6e-2, 8e-3, 4e-3, 2e-3};
  const std::vector<double> steps  = quick ? std::vector<double>{0.1} : std::vector<double>{0.3, 0.2, 0.1};
  const std::vector<double> stiffs = quick ? std::vector<double>{5e2} : std::vector<double>{5e2, 1e3, 2e3};
  const std::vector<std::size_t> sizes = quick ? std::vector<std::size_t>{100, 200} : std::vector<std::size_t>{100, 200, 400, 800};

  // The plan: every row with its setting, its packings (base seed) and the row it is measured
  // against (its reference curve).
  struct Row
  {
    std::string   problem, knob;
    double        value;
    bool          is_default;
    Setting       s;
    std::uint64_t base_seed;
    std::size_t   against;
  };
  std::vector<Row> plan;
  auto add = [&](Row r, bool self_reference = false) {
    if (self_reference)
      r.against = plan.size();
    plan.push_back(r);
    return plan.size() - 1;
  };
  for (bool wet : {false, true})
    {
      const std::string problem = wet ? "wet" : "dry";
      Setting r = ref;
      r.wet     = wet;
      const std::size_t truth = add({problem, "reference", 0.0, false, r, 1, 0}, true);
      auto sweep = [&](const std::string &knob, const std::vector<double> &values, auto set, double def_value) {
        for (double v : values)
          {
            Setting s = r;
            set(s, v);
            add({problem, knob, v, v == def_value, s, 1, truth});
          }
      };
      auto set_rate  = [](Setting &s, double v) { s.inertial_number = v; };
      auto set_step  = [](Setting &s, double v) { s.dt_factor = v; };
      auto set_stiff = [](Setting &s, double v) { s.stiffness_number = v; };
      sweep("inertial_number", rates, set_rate, def.inertial_number);
      sweep("time_step_factor", steps, set_step, def.dt_factor);
      sweep("stiffness_number", stiffs, set_stiff, def.stiffness_number);
      if (!quick)
        {
          sweep("refined:inertial_number", {0.5 * ref.inertial_number}, set_rate, -1.0);
          sweep("refined:time_step_factor", {0.5 * ref.dt_factor}, set_step, -1.0);
          sweep("refined:stiffness_number", {2.0 * ref.stiffness_number}, set_stiff, -1.0);
        }
      // The default setting itself (every knob at its default) against the reference, and the
      // noise floor: the same setting on three other packings against it. Errors below the floor
      // are not resolved by a three-packing ensemble.
      Setting d = def;
      d.wet     = wet;
      const std::size_t dflt = add({problem, "default", 0.0, true, d, 1, truth});
      add({problem, "noise_floor", 0.0, false, d, 1 + n_packings, dflt});
      // The default with one knob changed: the time step of the default until 2026-12-21, and
      // the coarser inertial number whose error (with the others at the reference) is within
      // the noise floor (a candidate).
      Setting fine_step = d;
      fine_step.dt_factor = 0.1;
      add({problem, "default+time_step_factor", 0.1, false, fine_step, 1, truth});
      Setting fast_rate = d;
      fast_rate.inertial_number = 8e-3;
      add({problem, "default+inertial_number", 8e-3, false, fast_rate, 1, truth});
      // Cell size at default numerics, against the largest cell (its own three packings).
      Setting big = d;
      big.n_grains = sizes.back();
      const std::size_t large = add({problem, "particles_per_cell", double(sizes.back()), false, big, 1, 0}, true);
      for (std::size_t n : sizes)
        if (n != sizes.back())
          {
            Setting s = big;
            s.n_grains = n;
            add({problem, "particles_per_cell", double(n), n == def.n_grains, s, 1, large});
          }
    }

  if (!only.empty())
    {
      // Rows are measured against rows added before them, so one pass from the end keeps
      // every row a kept row needs.
      std::vector<bool> keep(plan.size());
      for (std::size_t i = plan.size(); i-- > 0;)
        {
          keep[i] = keep[i] || only.find("," + plan[i].knob + ",") != std::string::npos;
          if (keep[i])
            keep[plan[i].against] = true;
        }
      std::vector<Row>         kept;
      std::vector<std::size_t> index(plan.size());
      for (std::size_t i = 0; i < plan.size(); ++i)
        if (keep[i])
          {
            index[i] = kept.size();
            kept.push_back(plan[i]);
            kept.back().against = index[plan[i].against];
          }
      if (kept.empty())
        {
          std::fprintf(stderr, "--only %s: no row has such a knob\n", only.substr(1, only.size() - 2).c_str());
          return 2;
        }
      plan = kept;
    }
  Runs runs;
  for (const Row &r : plan)
    runs.request(r.s, r.base_seed);
  const auto t0 = std::chrono::steady_clock::now();
  runs.run(jobs);
  const double campaign_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::vector<io::Json> rows;
  std::printf("%-5s %-26s %10s %9s %9s %9s %9s %8s\n", "case", "knob", "value", "wall_s", "err_L2", "err_peak",
              "err_res", "peak_Pa");
  for (const Row &r : plan)
    {
      const Curve c = runs.ensemble(r.s, r.base_seed);
      const Row  &a = plan[r.against];
      const Errors e = errors(c, runs.ensemble(a.s, a.base_seed));
      std::printf("%-5s %-26s %10.4g %9.2f %9.4f %9.4f %9.4f %8.2f\n", r.problem.c_str(), r.knob.c_str(), r.value,
                  c.wall_s, e.l2, e.peak, e.residual, c.peak());
      rows.push_back(row(r.problem, r.knob, r.value, r.is_default, c, e));
    }
  io::Json out;
  out.set("benchmark", "speed_vs_error");
  out.set("scene", "periodic simple shear at sigma_yy = 300 Pa to gamma = 0.3, D uniform in [0.8, 2.5] mm, mu = 0.4, "
                   "Cundall-Strack, e = 0.5; wet: w = 1 %");
  out.set("error_definition", "relative L2 over tau(gamma) sampled every 0.0025; peak (largest tau of the curve "
                              "smoothed over 5 samples) and residual (mean tau over gamma in [0.2, 0.3]) relative errors");
  out.set("tau_sampling", "tau_Pa[k] is the mean shear stress of the three packings at gamma = (k + 1) * 0.0025, "
                          "positive in the direction of shearing");
  out.set("quick", quick);
  if (!only.empty())
    out.set("only", only.substr(1, only.size() - 2));
  out.set("jobs", long(jobs));
  out.set("campaign_wall_s", campaign_s);
  out.set("results", rows);
  io::write_file_atomically(out_path, out.str() + "\n");
  std::printf("wrote %s (%.0f s)\n", out_path.c_str(), campaign_s);
  return 0;
}
