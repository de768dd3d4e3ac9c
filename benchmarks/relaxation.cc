// Ways of relaxing a DEM cell after an increment, measured on one cell of biaxial_512 (the
// comparison case of the coupling issue), where 59 % of the DEM steps are relaxation: 400
// frictional spheres (mu = 0.5, Cundall-Strack k_t = 2/7 k_n), D uniform in [1, 2] mm,
// rho_s = 2650 kg/m^3, k_n = 2.25e5 N/m, prepared at 100 kPa without friction. Path: 30
// increments of axial strain -1e-3 (yy) in plane strain (zz held), the lateral strain of each
// chosen by a servo so that sigma_xx stays near -100 kPa: a drained biaxial test through its
// peak. Each increment runs at inertial number 1e-2 (at most 1e-5 of strain per step), then
// relaxes until the unbalanced force ratio is below 0.05 and the stress is steady to 2 % of p
// over a window (biaxial_512's settings). The path's lateral strains are those of the default
// method; every other method replays them, so that all follow the same strain path.
// Methods:
//   default            Cundall local damping 0.2 during the relaxation, window 100 steps
//   window_50          the same with a window of 50 steps
//   damping_0.7        local damping 0.7
//   fire               FIRE (Bitzek et al. 2006, Phys. Rev. Lett. 97, 170201) without local
//                      damping: while the power F.v > 0 the velocities turn towards the forces,
//                      v <- (1 - a) v + a |v| F / |F| (translations and rotations apart, global
//                      norms), a from 0.1 decaying by 0.99 after 5 such steps; when F.v <= 0
//                      every velocity is zeroed and a reset; fixed time step
//   mass_scaling       dem::HomogenizationSettings::mass_scaling: every grain given the mass of
//                      the heaviest during the update, the time step sqrt(m_max / m_min)
//                      longer; window 100 (the equilibrium does not depend on the masses, the
//                      path to it does)
//   mass_scaling_w50   the same with a window of 50 steps
//   check_25, check_10 the default's criterion (the change over a whole window of 100 steps)
//                      tested every 25 or 10 steps instead of once per window
//                      (dem::RelaxCriterion::check_interval); the same with mass scaling
//   mass_scaling_w50_dt2, _w25_dt2, _w50_dt3
//                      mass scaling with the time step 2 or 3 times longer ('update time step
//                      factor' 0.2 or 0.3 of biaxial_512, 'maximum strain per step' scaled with
//                      it), relaxation windows of 50 or 25 steps
//   default_dt_1e-9    the default with the time step 1e-9 longer: the spread that any change
//                      of round-off brings to this chaotic system (the floor of the comparison)
// Reported per method: DEM steps over the path (relative to the default), and the deviator
// q(axial strain) against the default's: the largest difference and the RMS difference over the
// path, over the default's peak q.
// Usage: bench_relaxation OUT.json
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "benchmarks/output_argument.h"
#include "dem/homogenization.h"
#include "dem/io.h"
#include "dem/program.h"

using namespace meniscus;
using namespace meniscus::dem;

namespace
{
constexpr int    n_increments = 30;
constexpr double axial        = -1e-3;
constexpr double lateral_p    = 1e5; // [Pa], compression positive

PeriodicCell prepared()
{
  PeriodicCell c;
  c.material.density              = 2650.0;
  c.material.normal_stiffness     = 2.25e5;
  c.material.damping_ratio        = law::damping_ratio_from_restitution(0.5);
  c.material.tangential_stiffness = 2.0 / 7.0 * c.material.normal_stiffness;
  PrepareSpec spec;
  spec.n_grains        = 400;
  spec.seed            = 7;
  spec.sizes.d_min     = 1e-3;
  spec.sizes.d_max     = 2e-3;
  spec.target_pressure = 1e5;
  spec.friction        = 0.0;
  run_preparation(c, spec, 0.2);
  c.material.friction = 0.5;
  c.local_damping     = 0.0;
  c.L.setZero();
  return c;
}

struct Method
{
  std::string name;
  double      damping   = 0.2;
  int         window    = 100;
  bool        fire      = false;
  bool        mass      = false;
  double      dt_factor = 1.0; ///< time step multiplier (and round-off probe)
  int         check     = 0;   ///< RelaxCriterion::check_interval (0: once per window)
};

/// One FIRE step (see the file comment) before a plain DEM step.
struct Fire
{
  double a = 0.1;
  int    positive = 0;
  void   step(PeriodicCell &c)
  {
    Grains &g = c.grains;
    double power = 0, vv = 0, ff = 0, ww = 0, tt = 0;
    for (std::size_t i = 0; i < g.size(); ++i)
      {
        power += g.f[i].dot(g.v[i]) + g.t[i].dot(g.w[i]);
        vv += g.v[i].squaredNorm(), ff += g.f[i].squaredNorm();
        ww += g.w[i].squaredNorm(), tt += g.t[i].squaredNorm();
      }
    if (power > 0.0)
      {
        const double sv = ff > 0 ? std::sqrt(vv / ff) : 0.0, sw = tt > 0 ? std::sqrt(ww / tt) : 0.0;
        for (std::size_t i = 0; i < g.size(); ++i)
          {
            g.v[i] = (1 - a) * g.v[i] + a * sv * g.f[i];
            g.w[i] = (1 - a) * g.w[i] + a * sw * g.t[i];
          }
        if (++positive > 5)
          a *= 0.99;
      }
    else
      {
        for (std::size_t i = 0; i < g.size(); ++i)
          g.v[i].setZero(), g.w[i].setZero();
        a        = 0.1;
        positive = 0;
      }
    c.run(1);
  }
};

/// The criterion of biaxial_512's cells: ufr <= 0.05, stress steady to 2 % of p over a window.
RelaxCriterion criterion(const Method &m, std::int64_t max_steps)
{
  RelaxCriterion rc{0.05, 0.02, 1.0, m.window, max_steps};
  rc.check_interval = m.check;
  return rc;
}

/// FIRE's relaxation at fixed cell until the criterion holds (at most 1000 steps).
std::int64_t fire_relax(PeriodicCell &c, const Method &m)
{
  c.local_damping = 0.0;
  RelaxMonitor monitor(criterion(m, 1000), c.stress());
  Fire         fire;
  bool         relaxed = false;
  while (!relaxed && monitor.running())
    {
      for (std::int64_t k = 0; k < monitor.interval(); ++k)
        fire.step(c);
      relaxed = monitor.sample(c.stress(), c.unbalanced_force_ratio());
    }
  return monitor.steps();
}

/// One update through dem::apply_increment (biaxial_512's cell settings, with the method's
/// relaxation and mass scaling); returns its DEM steps.
std::int64_t update(PeriodicCell &c, const Mat3 &H, const Method &m)
{
  const double dt0 = c.dt;
  c.dt *= m.dt_factor;
  HomogenizationSettings hs;
  hs.inertial_number     = 1e-2;
  hs.max_strain_per_step = 1e-5 * m.dt_factor;
  hs.relax               = criterion(m, m.fire ? 0 : 1000);
  hs.relax_local_damping = m.damping;
  hs.mass_scaling        = m.mass;
  std::int64_t steps = apply_increment(c, H, hs).steps;
  if (m.fire)
    steps += fire_relax(c, m);
  c.dt = dt0;
  return steps;
}

Mat3 increment(double lateral)
{
  Mat3 H = Mat3::Zero();
  H(0, 0) = lateral;
  H(1, 1) = axial;
  return H;
}
} // namespace

int main(int argc, char **argv)
{
  if (argc != 2 || !bench::output_argument_ok(argv[0], argv[1], "OUT.json"))
    return 2;
  const PeriodicCell start = prepared();
  std::printf("# prepared: 400 grains, p = %.0f Pa\n", mean_pressure(start.stress()));
  const std::vector<Method> methods = {{"default"},
                                       {"window_50", 0.2, 50},
                                       {"damping_0.7", 0.7, 100},
                                       {"fire", 0.0, 100, true},
                                       {"mass_scaling", 0.2, 100, false, true},
                                       {"mass_scaling_w50", 0.2, 50, false, true},
                                       {"check_25", 0.2, 100, false, false, 1.0, 25},
                                       {"check_10", 0.2, 100, false, false, 1.0, 10},
                                       {"mass_scaling_check_25", 0.2, 100, false, true, 1.0, 25},
                                       {"mass_scaling_w50_check_10", 0.2, 50, false, true, 1.0, 10},
                                       {"mass_scaling_w50_dt2", 0.2, 50, false, true, 2.0},
                                       {"mass_scaling_w25_dt2", 0.2, 25, false, true, 2.0},
                                       {"mass_scaling_w50_dt3", 0.2, 50, false, true, 3.0},
                                       {"default_dt_1e-9", 0.2, 100, false, false, 1.0 + 1e-9}};
  // The default fixes the path: after each increment the next lateral strain is corrected by
  // the lateral stress error over a servo modulus of 5e7 Pa (first guess: a third of the axial
  // strain, extension), so that sigma_xx stays near -100 kPa.
  std::vector<double> lateral;
  std::vector<std::vector<double>> q(methods.size());
  std::vector<std::int64_t>        steps(methods.size(), 0);
  {
    PeriodicCell c   = start;
    double       lat = -axial / 3.0;
    for (int k = 0; k < n_increments; ++k)
      {
        lateral.push_back(lat);
        steps[0] += update(c, increment(lat), methods[0]);
        q[0].push_back(deviatoric_stress(c.stress()));
        // tension positive: sigma_xx below -1e5 (too compressed) asks for more extension
        lat = std::clamp(lat - (c.stress()(0, 0) + lateral_p) / 5e7, 0.0, 3e-3);
      }
  }
  for (std::size_t m = 1; m < methods.size(); ++m)
    {
      PeriodicCell c = start;
      for (int k = 0; k < n_increments; ++k)
        {
          steps[m] += update(c, increment(lateral[k]), methods[m]);
          q[m].push_back(deviatoric_stress(c.stress()));
        }
    }
  const double peak = *std::max_element(q[0].begin(), q[0].end());
  std::printf("default: peak q %.0f Pa at increment %ld of %d; q at the end %.0f Pa\n", peak,
              long(std::max_element(q[0].begin(), q[0].end()) - q[0].begin()) + 1, n_increments, q[0].back());
  std::printf("%-26s %10s %14s %16s %16s\n", "method", "DEM steps", "vs default", "max |dq|/peak", "rms dq/peak");
  std::vector<io::Json> rows;
  for (std::size_t m = 0; m < methods.size(); ++m)
    {
      double worst = 0, sum2 = 0;
      for (int k = 0; k < n_increments; ++k)
        {
          const double d = std::abs(q[m][k] - q[0][k]) / peak;
          worst = std::max(worst, d);
          sum2 += d * d;
        }
      const double rms = std::sqrt(sum2 / n_increments), ratio = double(steps[m]) / steps[0];
      std::printf("%-26s %10ld %14.3f %16.4f %16.4f\n", methods[m].name.c_str(), long(steps[m]), ratio, worst, rms);
      io::Json j;
      j.set("method", methods[m].name);
      j.set("dem_steps", static_cast<long>(steps[m]));
      j.set("dem_steps_over_default", ratio);
      j.set("max_dq_over_peak", worst);
      j.set("rms_dq_over_peak", rms);
      j.set("q_Pa", q[m]);
      rows.push_back(j);
    }
  io::Json out;
  out.set("benchmark", "relaxation");
  out.set("scene", "one biaxial_512 cell: 400 spheres, mu = 0.5, k_n = 2.25e5 N/m, D in [1,2] mm, 100 kPa; "
                   "30 plane-strain increments of -1e-3 axial strain at sigma_xx ~ -100 kPa (lateral servo), "
                   "I = 1e-2, relaxation to ufr <= 0.05 and stress steady to 2 % of p");
  out.set("lateral_strain_per_increment", lateral);
  out.set("peak_q_default_Pa", peak);
  out.set("results", rows);
  bench::write_results(argv[1], out);
  return 0;
}
