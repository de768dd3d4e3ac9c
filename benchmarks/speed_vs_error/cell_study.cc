// Speed against error of the cell test: simple shear at constant normal stress, dry and wet.
//
// Scene (the RVE examples' simple shear): diameters uniform in [0.8, 2.5] mm, 2600 kg/m^3,
// normal stress sigma_yy = 300 Pa held by the servo, L_xy driven, grain friction 0.4,
// Cundall-Strack k_t = 2/7 k_n, e = 0.5, shear strain 0.10; wet: w = 1 %, gamma = 0.073 N/m.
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
// peak (largest tau) and residual (mean tau over gamma in [0.07, 0.10]).
//
// Usage: bench_speed_vs_error OUT.json [--quick]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "dem/program.h"

using namespace meniscus;
using namespace meniscus::dem;

namespace
{
constexpr double sigma_n   = 300.0;  // [Pa]
constexpr double d_min     = 0.8e-3; // [m]
constexpr double d_max     = 2.5e-3; // [m]
constexpr double density   = 2600.0; // [kg/m^3]
constexpr double gamma_end = 0.10;   // shear strain at the end of the test [-]
constexpr double d_gamma   = 0.0025; // sampling of the curve [-]

struct Setting
{
  std::size_t   n_grains        = 400;
  double        inertial_number = 2e-3;
  double        dt_factor       = 0.1;
  double        stiffness_number = 2e3;
  std::uint64_t seed            = 1;
  bool          wet             = false;
};

struct Curve
{
  std::vector<double> tau; // [Pa] at gamma = k d_gamma, k = 1..
  double wall_s = 0.0;
  double peak() const { return *std::max_element(tau.begin(), tau.end()); }
  double residual() const
  {
    double s = 0.0;
    int    n = 0;
    for (std::size_t k = 0; k < tau.size(); ++k)
      if ((k + 1) * d_gamma >= 0.07 - 1e-12)
        s += tau[k], ++n;
    return s / n;
  }
};

double mean_d() { return 0.5 * (d_min + d_max); } // number mean of the uniform distribution

// A prepared packing for (n, stiffness number, seed); preparation is not part of the cost of a
// test (a packing library is built once and reused by every Gauss point).
const PeriodicCell &prepared(const Setting &s)
{
  static std::map<std::tuple<std::size_t, double, std::uint64_t>, PeriodicCell> cache;
  const auto key = std::make_tuple(s.n_grains, s.stiffness_number, s.seed);
  auto it = cache.find(key);
  if (it != cache.end())
    return it->second;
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
  return cache.emplace(key, std::move(c)).first->second;
}

Curve shear(const Setting &s)
{
  PeriodicCell c = prepared(s);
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
Curve ensemble(Setting s, std::uint64_t base_seed = 1)
{
  Curve mean;
  const int n = 3;
  for (int k = 0; k < n; ++k)
    {
      s.seed = base_seed + k;
      const Curve c = shear(s);
      if (mean.tau.empty())
        mean.tau.assign(c.tau.size(), 0.0);
      for (std::size_t q = 0; q < std::min(c.tau.size(), mean.tau.size()); ++q)
        mean.tau[q] += c.tau[q] / n;
      mean.wall_s += c.wall_s / n;
    }
  return mean;
}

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
  return j;
}
} // namespace

int main(int argc, char **argv)
{
  if (argc < 2)
    {
      std::fprintf(stderr, "usage: %s OUT.json [--quick]\n", argv[0]);
      return 2;
    }
  const bool quick = argc > 2 && std::strcmp(argv[2], "--quick") == 0;
  // Defaults (those of examples/rve/simple_shear_*.prm) and the reference of each knob.
  const Setting def;
  Setting ref = def;
  // The reference is the finest setting this 2-core machine affords for the whole study
  // (about 45 s per packing); the sweeps show how the error falls toward it.
  ref.inertial_number  = quick ? 2e-3 : 1e-3;
  ref.dt_factor        = quick ? 0.1 : 0.05;
  ref.stiffness_number = quick ? 2e3 : 4e3;
  const std::vector<double> rates  = quick ? std::vector<double>{8e-3} : std::vector<double>{1.6e-2, 8e-3, 4e-3, 2e-3};
  const std::vector<double> steps  = quick ? std::vector<double>{0.3} : std::vector<double>{0.3, 0.2, 0.1};
  const std::vector<double> stiffs = quick ? std::vector<double>{5e2} : std::vector<double>{5e2, 1e3, 2e3};
  const std::vector<std::size_t> sizes = quick ? std::vector<std::size_t>{100, 200} : std::vector<std::size_t>{100, 200, 400, 800};

  std::vector<io::Json> rows;
  std::printf("%-5s %-18s %10s %9s %9s %9s %9s %8s\n", "case", "knob", "value", "wall_s", "err_L2", "err_peak",
              "err_res", "peak_Pa");
  auto report = [&](const std::string &problem, const std::string &knob, double value, bool is_def, const Curve &c,
                    const Curve &r) {
    const Errors e = errors(c, r);
    std::printf("%-5s %-18s %10.4g %9.2f %9.4f %9.4f %9.4f %8.2f\n", problem.c_str(), knob.c_str(), value, c.wall_s,
                e.l2, e.peak, e.residual, c.peak());
    std::fflush(stdout);
    rows.push_back(row(problem, knob, value, is_def, c, e));
  };

  for (bool wet : {false, true})
    {
      const std::string problem = wet ? "wet" : "dry";
      Setting r = ref;
      r.wet     = wet;
      const Curve truth = ensemble(r);
      report(problem, "reference", 0.0, false, truth, truth);
      auto sweep = [&](const std::string &knob, const std::vector<double> &values, auto set, double def_value) {
        for (double v : values)
          {
            Setting s = r;
            set(s, v);
            report(problem, knob, v, v == def_value, ensemble(s), truth);
          }
      };
      sweep("inertial_number", rates, [](Setting &s, double v) { s.inertial_number = v; }, def.inertial_number);
      sweep("time_step_factor", steps, [](Setting &s, double v) { s.dt_factor = v; }, def.dt_factor);
      sweep("stiffness_number", stiffs, [](Setting &s, double v) { s.stiffness_number = v; }, def.stiffness_number);
      {
        // The default setting itself (every knob at its default) against the reference.
        Setting s = def;
        s.wet     = wet;
        const Curve d = ensemble(s);
        report(problem, "default", 0.0, true, d, truth);
        // Noise floor: the same default setting on three other packings. Errors below this are
        // not resolved by a three-packing ensemble.
        report(problem, "noise_floor", 0.0, false, ensemble(s, 4), d);
      }
      // Cell size at default numerics, against the largest cell (its own three packings).
      Setting big = def;
      big.wet      = wet;
      big.n_grains = sizes.back();
      const Curve large = ensemble(big);
      for (std::size_t n : sizes)
        {
          Setting s = big;
          s.n_grains = n;
          report(problem, "particles_per_cell", double(n), n == def.n_grains, n == sizes.back() ? large : ensemble(s),
                 large);
        }
    }
  io::Json out;
  out.set("benchmark", "speed_vs_error");
  out.set("scene", "periodic simple shear at sigma_yy = 300 Pa to gamma = 0.1, D uniform in [0.8, 2.5] mm, mu = 0.4, "
                   "Cundall-Strack, e = 0.5; wet: w = 1 %");
  out.set("error_definition", "relative L2 over tau(gamma) sampled every 0.0025; peak and residual (gamma in [0.07, "
                              "0.1]) relative errors");
  out.set("quick", quick);
  out.set("results", rows);
  io::write_file_atomically(argv[1], out.str() + "\n");
  std::printf("wrote %s\n", argv[1]);
  return 0;
}
