// Hard numerical cases of the DEM engine (issue 8). Each test drives a periodic cell into a
// state users reach by accident (pulled apart, unconfined, very polydisperse, unstable time
// step, long cyclic loading, very large shear) and checks that it ends without NaN, loses
// nothing and says what happened. HardCases.* run in CI; HardCasesLong.* carry the `long` label.
//
// Existing hard cases are not repeated here: tests/dem/test_cyclic.cc (1000 wet cycles: water,
// list growth, heating; forced unstable step caught) and tests/dem/test_periodic_cell.cc
// (list against brute force after a forced rebuild at shear strain 10 and at diameter ratio 10
// in a gas). This file extends them where they stop.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <unistd.h>

#include "tests/dem/common.h"

using namespace meniscus::dem;
using namespace meniscus::dem::testing;

namespace
{
/// Number of brute-force pairs that the cell's current Verlet list does not hold (same grains,
/// same branch vector to 1e-9 of the grain size: the image is identified by its geometry, so
/// the check does not depend on the lattice basis the cell uses internally).
int missing_from_list(const PeriodicCell &c, const std::multimap<std::pair<int, int>, Vec3> &bf)
{
  std::multimap<std::pair<int, int>, Vec3> listed;
  for (const auto &p : c.pairs())
    listed.emplace(std::make_pair(int(p.i), int(p.j)), c.branch(p));
  const double tol = 1e-9 * 2.0 * c.grains.r[0];
  int missing = 0;
  for (const auto &[key, l] : bf)
    {
      bool found = false;
      auto range = listed.equal_range(key);
      for (auto it = range.first; it != range.second && !found; ++it)
        found = (it->second - l).norm() < tol;
      missing += !found;
    }
  return missing;
}

std::string fresh_directory(const std::string &name)
{
  const auto dir = std::filesystem::temp_directory_path() / ("meniscus_robustness_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

bool all_finite(const PeriodicCell &c)
{
  for (std::size_t i = 0; i < c.grains.size(); ++i)
    if (!c.grains.x[i].allFinite() || !c.grains.v[i].allFinite() || !c.grains.w[i].allFinite())
      return false;
  return c.stress().allFinite() && c.h.allFinite();
}

/// The jammed packing of common.h wetted at w = 1 % and relaxed at 1 kPa.
const PeriodicCell &wet_packing()
{
  static PeriodicCell cell = [] {
    PeriodicCell c = loaded_packing();
    c.set_water_content(0.01);
    Program prog;
    prog.progress = false;
    Stage s;
    s.kind  = StageKind::relax;
    s.local_damping = 0.7;
    s.relax.ufr_tolerance = 0.02;
    s.relax.max_steps = 100000;
    for (int a = 0; a < 3; ++a)
      {
        s.control.stress_driven[a] = true;
        s.control.target_stress[a] = -1000.0;
      }
    prog.stages.push_back(s);
    ProgramRunner(c, prog).run();
    c.L.setZero();
    c.grains.clear_motion();
    c.run(1);
    return c;
  }();
  return cell;
}

/// Largest capillary force a bridge can exert (at contact, eq. 3 with gap <= 0) [N].
double max_bridge_force(const PeriodicCell &c, std::size_t p)
{
  return std::abs(law::capillary_force(c.bridges()[p].law, 0.0));
}
} // namespace

// (a) A wet cell pulled into isotropic tension far beyond its capillary tensile strength. It
// breaks into clumps held by their own bridges (capillary attraction gathers grains), so not
// every bridge breaks; what is lost is the network spanning the cell, and the cell says so.
TEST(HardCases, WetCellPulledApartLosesItsNetworkCleanly)
{
  PeriodicCell c = wet_packing();
  const double total = c.water.total;
  const double p_cap0 = -mean_pressure(c.stress_capillary()); // > 0: the bridges pull
  const std::int64_t bridges0 = c.n_bridges();
  ASSERT_GT(bridges0, 0);
  ASSERT_GT(p_cap0, 0.0);
  ASSERT_TRUE(network_spans_cell(c)); // the jammed wet packing carries its stress
  // Strain of 1 per axis (solid fraction 0.63 -> 0.03): every gap between clumps grows by
  // ~1.7 <D>, ten rupture distances (delta_0 = V_b^(1/3) ~ 0.17 <D> at w = 1 %). Strain per
  // step 1e-4 (inertial number ~0.1 at p_cap): slow enough that the contacts open (overlap
  // ~ p <D>^2 / k_n ~ 2e-7 m) before the bridges stretch, fast enough that the grains cannot
  // regroup into strands that follow the cell (at 2e-5 per step and a strain of 0.5, a
  // tenuous spanning network of bridges survives).
  Program prog;
  prog.progress = false;
  Stage pull;
  pull.kind = StageKind::load;
  pull.label = "pull apart";
  pull.control.L = (1e-4 / c.dt) * Mat3::Identity();
  pull.strain_amount = 1.0;
  prog.stages.push_back(pull);
  Stage hold; // the cell held still while the clumps come to rest
  hold.kind = StageKind::relax;
  hold.label = "hold";
  hold.relax.max_steps = 20000;
  prog.stages.push_back(hold);
  double peak_tension = 0.0;
  {
    PeriodicCell probe = c; // the same pull, watched step by step
    probe.L = pull.control.L;
    for (int k = 0; k < 10000; ++k)
      {
        probe.run(1);
        ASSERT_TRUE(all_finite(probe)) << "step " << k;
        peak_tension = std::max(peak_tension, -mean_pressure(probe.stress()));
      }
  }
  const auto reports = ProgramRunner(c, prog).run();
  ASSERT_EQ(reports.size(), 2u);
  std::cout << "p_cap0 " << p_cap0 << " peak tension " << peak_tension << " bridges " << c.n_bridges() << "/"
            << bridges0 << " contacts " << c.n_contacts() << " |stress| " << c.stress().norm() << "\n";
  // The cell reports its state: the network no longer spans the cell.
  EXPECT_TRUE(reports[0].network_lost);
  EXPECT_TRUE(reports[1].network_lost);
  EXPECT_EQ(reports[1].n_bridges, c.n_bridges());
  EXPECT_TRUE(all_finite(c));
  // Separate clumps at rest carry no macroscopic stress: the Love-Weber sum over a free body in
  // equilibrium vanishes. 2 % of the capillary pressure at rest allows their residual motion.
  EXPECT_LT(c.stress().norm(), 0.02 * p_cap0);
  // Bridges broke (their water went back to the free water), none was lost.
  EXPECT_LT(c.n_bridges(), bridges0);
  EXPECT_GT(c.water.ruptured, 0);
  EXPECT_LT(std::abs(c.water_in_bridges() + c.water.free - total), 1e-12 * total);
  // It went through tension on the way: the contacts open long before the bridges stretch
  // (force decay length R / |A| ~ 1e-4 m), so the peak tension is most of the capillary
  // pressure at rest; it cannot exceed it by more than the branch growth at the peak (bridge
  // forces are largest at contact, eq. 3) plus the few bridges that form on the way.
  EXPECT_GT(peak_tension, 0.5 * p_cap0);
  EXPECT_LT(peak_tension, 1.1 * p_cap0);
}

// (b) Near-zero confinement with cohesion: the wet cell is unloaded to p -> 0 (all three normal
// stresses servo-controlled to 0), then sheared at zero normal stress. The cohesion number
// f_max / (p <D>^2) grows without bound as p -> 0.
TEST(HardCases, UnconfinedWetCellStaysCohesive)
{
  PeriodicCell c = wet_packing();
  const std::int64_t bridges0 = c.n_bridges();
  const double phi0 = c.solid_fraction();
  const double d    = mean_diameter(c.grains);
  double f_max = 0.0;
  for (std::size_t p = 0; p < c.bridges().size(); ++p)
    if (c.pairs()[p].state & Pair::has_bridge)
      f_max = std::max(f_max, max_bridge_force(c, p));

  Program prog;
  prog.progress = false;
  Stage unload;
  unload.kind = StageKind::relax;
  unload.label = "unload to p = 0";
  unload.local_damping = 0.3;
  unload.relax.ufr_tolerance = 0.02;
  unload.relax.max_steps = 60000;
  for (int a = 0; a < 3; ++a)
    unload.control.stress_driven[a] = true; // targets 0 Pa
  unload.control.max_rate = 1.0;
  prog.stages.push_back(unload);
  // Simple shear at zero normal stress, inertial number ~5e-3 at the capillary pressure.
  Stage shear = unload;
  shear.kind = StageKind::load;
  shear.label = "shear at p = 0";
  shear.local_damping = 0.0;
  shear.control.L(0, 1) = 0.3;
  shear.control.max_rate = 5.0;
  shear.strain_amount = 0.03;
  prog.stages.push_back(shear);
  const auto reports = ProgramRunner(c, prog).run();
  ASSERT_EQ(reports.size(), 2u);
  const double p_cap = -mean_pressure(c.stress_capillary());
  const double p     = mean_pressure(c.stress());
  const double p_relaxed = mean_pressure(reports[0].stress);
  std::cout << "p " << p << " p_cap " << p_cap << " sigma_xy " << c.stress()(0, 1) << " f_max " << f_max
            << " bridges " << c.n_bridges() << "/" << bridges0 << " phi " << c.solid_fraction() << "/" << phi0
            << " conv " << reports[0].converged << " steps " << reports[0].steps << " p relaxed " << p_relaxed
            << " diag " << reports[0].stress.diagonal().transpose() << "\n";
  EXPECT_TRUE(all_finite(c));
  // p -> 0: the unloading relaxation ends only when every normal stress is within its
  // tolerance, 1e-2 of max(|target|, 1 Pa) = 0.01 Pa: a cohesion number f_max / (p <D>^2) of
  // order 1e4. While shearing the servo (gain 0.2 per step, rate cap 5/s) tracks p = 0 within
  // 10 % of the capillary pressure against the dilatancy of the shear.
  ASSERT_TRUE(reports[0].converged);
  for (int a = 0; a < 3; ++a)
    EXPECT_LE(std::abs(reports[0].stress(a, a)), 0.01 + 1e-12);
  EXPECT_GT(f_max / (std::max(std::abs(p_relaxed), 1e-300) * d * d), 1e3);
  EXPECT_LT(std::abs(p), 0.1 * p_cap);
  // Stays cohesive: the bridges hold the grains together (no dispersal, network kept) and the
  // cell has shear strength at zero normal stress, i.e. a cohesion. Mohr-Coulomb on the
  // capillary pressure as effective stress: tau ~ tan(phi) p_cap with tan(phi) ~ 0.3-0.5 for
  // mu = 0.4, so at least 0.1 p_cap after 3 % of shear (sigma_xy > 0 resists v_x = L_xy y).
  EXPECT_FALSE(reports[1].network_lost);
  EXPECT_GT(c.n_bridges(), 0.8 * bridges0);
  EXPECT_GT(c.solid_fraction(), 0.9 * phi0);
  EXPECT_GT(c.stress()(0, 1), 0.1 * p_cap);
}

// (c) Diameter ratio 10: the time step comes from the smallest mass; a jammed packing has a
// symmetric stress at equilibrium and a complete neighbour list.
TEST(HardCases, DiameterRatioTenPacking)
{
  PeriodicCell c;
  Program prog;
  prog.progress = false;
  Stage s;
  s.kind = StageKind::prepare;
  s.prepare.n_grains = 150;
  s.prepare.seed = 3;
  // 15 diameters evenly spaced in [0.2, 2] mm, each used 10 times: the ratio is exactly 10.
  const std::string list = fresh_directory("ratio10") + "/diameters.txt";
  {
    std::ofstream os(list);
    for (int k = 0; k < 15; ++k)
      os << 0.2e-3 + k * (1.8e-3 / 14) << "\n";
  }
  s.prepare.sizes.kind      = SizeDistribution::list;
  s.prepare.sizes.list_file = list;
  s.prepare.target_pressure = 1000.0;
  s.local_damping = 0.7;
  s.relax.ufr_tolerance = 0.05;
  prog.stages.push_back(s);
  // Preparation is frictionless (no tangential force, hence a trivially symmetric stress):
  // shear the packing by 0.2 % with friction 0.4 to load the tangential springs, then hold
  // the cell still until equilibrium.
  Stage shear;
  shear.kind = StageKind::load;
  shear.label = "shear";
  shear.control.L(0, 1) = 1.0;
  shear.strain_amount = 2e-3;
  prog.stages.push_back(shear);
  Stage hold;
  hold.kind = StageKind::relax;
  hold.label = "hold";
  hold.local_damping = 0.7;
  hold.relax.ufr_tolerance = 0.02;
  prog.stages.push_back(hold);
  const auto reports = ProgramRunner(c, prog).run();
  double r_min = 1e300, r_max = 0.0;
  for (double r : c.grains.r)
    r_min = std::min(r_min, r), r_max = std::max(r_max, r);
  ASSERT_NEAR(r_max / r_min, 10.0, 1e-9);
  // dt = 0.1 sqrt(m_min / k_n), m_min of the smallest grain evaluated independently; equal to
  // round-off (the same formula, not the same code path).
  const double m_min = c.material.density * 4.0 / 3.0 * law::pi * r_min * r_min * r_min;
  EXPECT_NEAR(c.dt, 0.1 * std::sqrt(m_min / c.material.normal_stiffness), 1e-12 * c.dt);
  ASSERT_TRUE(reports[2].converged);
  c.L.setZero();
  c.run(1);
  const Mat3 sigma = c.stress();
  const double p = mean_pressure(sigma);
  // The scale the asymmetry would have if no grain were in rotational equilibrium:
  // (1/V) sum |l| |f_t| over the contacts (Cundall-Strack: |f_t| = k_t |u_t|).
  double tangential = 0.0;
  for (const auto &P : c.pairs())
    if (P.state & Pair::in_contact)
      tangential += c.branch(P).norm() * c.material.tangential_stiffness * P.u_t.norm();
  tangential /= c.volume();
  ASSERT_GT(tangential, 0.05 * p) << "the tangential forces are too small for the check to mean anything";
  std::cout << "ratio " << r_max / r_min << " p " << p << " asym " << (sigma - sigma.transpose()).norm() / p
            << " ufr " << c.unbalanced_force_ratio() << " steps " << reports[0].steps << " + " << reports[2].steps
            << " tangential " << tangential / p << "\n";
  EXPECT_GT(p, 0.0);
  // Love-Weber asymmetry: (1/V) sum |l| (f_t x n) is minus the sum of the torques on the grains
  // (lever arms l_i + l_j = |l|), zero at rotational equilibrium. The hold stage ends at an
  // unbalanced force ratio of 0.02, so residual torques are a few percent of the tangential
  // scale: 2e-2 of p (the bound of test_periodic_cell.cc).
  EXPECT_LT((sigma - sigma.transpose()).norm(), 2e-2 * p);
  // Every touching pair (gap < 0) and every pair within the skin is in the list.
  const auto bf = brute_force_pairs(c, c.h, 1, 0.0);
  ASSERT_GT(bf.size(), c.grains.size()); // jammed: more contacts than grains
  EXPECT_EQ(missing_from_list(c, bf), 0);
}

// (d) Time step near and above the stable limit. Extends test_cyclic.cc's case (0.8 refused,
// 2.5 forced and caught): the limit itself runs without a false alarm, and for every forced
// unstable step the run stops before a single non-finite number reaches history.csv.
namespace
{
Program dry_shear_program(const std::string &dir)
{
  Program prog;
  prog.progress = false;
  prog.output_interval = 20;
  prog.output_directory = dir;
  Stage s;
  s.kind = StageKind::load;
  s.label = "shear";
  s.control.L(0, 1) = 1.0;
  s.strain_amount = 0.05;
  prog.stages.push_back(s);
  return prog;
}


/// Numbers of history.csv that are not finite, and the number of data rows.
std::pair<int, int> non_finite_in_history(const std::string &file)
{
  std::ifstream is(file);
  std::string line;
  std::getline(is, line); // header
  int bad = 0, rows = 0;
  while (std::getline(is, line))
    {
      ++rows;
      std::stringstream ls(line);
      std::string tok;
      while (std::getline(ls, tok, ','))
        bad += !std::isfinite(std::strtod(tok.c_str(), nullptr)) || tok.find("nan") != std::string::npos ||
               tok.find("inf") != std::string::npos;
    }
  return {bad, rows};
}
} // namespace

TEST(HardCases, TimeStepAtTheLimitRunsAboveItIsCaughtBeforeOutput)
{
  {
    PeriodicCell c = loaded_packing();
    EXPECT_NO_THROW(c.set_time_step_factor(0.5));
    EXPECT_THROW(c.set_time_step_factor(0.5000001), InputError);
    // At the limit itself: the energy check must not raise a false alarm.
    const std::string dir = fresh_directory("limit");
    const Program prog = dry_shear_program(dir);
    EXPECT_NO_THROW(ProgramRunner(c, prog).run());
    EXPECT_TRUE(all_finite(c));
    std::filesystem::remove_all(dir);
  }
  {
    // Forced above the limit but still stable here (the dashpots damp the fastest modes): it
    // runs, and the energy check does not raise a false alarm.
    PeriodicCell c = loaded_packing();
    c.set_time_step_factor(0.8, /*force=*/true);
    const std::string dir = fresh_directory("forced_stable");
    EXPECT_NO_THROW(ProgramRunner(c, dry_shear_program(dir)).run());
    EXPECT_TRUE(all_finite(c));
    std::filesystem::remove_all(dir);
  }
  // Certainly unstable: above 2 sqrt(m_eff/k_n) = 1.41 sqrt(m_min/k_n) even the slowest mode of
  // two smallest grains in contact diverges. Between 0.8 and 1.41 whether a packing goes unstable
  // depends on its contacts (1.2 did in one build's packing and not in another's).
  for (double factor : {1.6, 2.5, 5.0})
    {
      PeriodicCell c = loaded_packing();
      c.set_time_step_factor(factor, /*force=*/true);
      const std::string dir = fresh_directory("unstable");
      const Program prog = dry_shear_program(dir);
      std::string message;
      try
        {
          ProgramRunner(c, prog).run();
        }
      catch (const RunError &e)
        {
          message = e.what();
        }
      std::cout << factor << ": " << message << "\n";
      // Caught by the energy budget, before the stress is even non-finite.
      EXPECT_NE(message.find("energy check failed"), std::string::npos) << "factor " << factor << ": " << message;
      const auto [bad, rows] = non_finite_in_history(dir + "/history.csv");
      EXPECT_EQ(bad, 0) << "factor " << factor << ": " << rows << " rows";
      std::filesystem::remove_all(dir);
    }
}

// (e) Energy over many small cycles, dry (the wet case of test_cyclic.cc cannot close an energy
// budget: capillary potential energy is not tracked). Over every closed strain cycle the work
// done on the cell minus the change of stored (elastic + kinetic) energy is the dissipation
// (dashpots, Coulomb sliding), which cannot be negative: an integrator that creates energy
// shows up as negative dissipation, a slow drift as a growing stored energy at zero strain.
namespace
{
void check_dry_cycles(int n_cycles)
{
  PeriodicCell c = loaded_packing();
  c.compute_stiffness = false;
  const double amplitude = 2e-4;
  const int    steps_per_leg = 50;
  const double rate = amplitude / (steps_per_leg * c.dt);
  const double V = c.volume();
  Mat3 sigma_prev = c.stress(), D_prev = Mat3::Zero();
  double work = 0.0;
  double e_prev = c.elastic_energy() + c.kinetic_energy();
  const double e_start = e_prev;
  double min_dissipation = 1e300, total_dissipation = 0.0, e_min = 1e300, e_max = 0.0;
  const std::size_t pairs0 = c.pairs().size();
  for (int cycle = 0; cycle < n_cycles; ++cycle)
    {
      for (int leg = 0; leg < 4; ++leg)
        for (int k = 0; k < steps_per_leg; ++k)
          {
            c.L.setZero();
            c.L(0, 1) = (leg == 0 || leg == 3) ? rate : -rate;
            const Mat3 D = 0.5 * (c.L + c.L.transpose());
            c.run(1);
            // c.stress() is now the stress at the start of this step; the work of the
            // previous step uses the trapezoid of its two end stresses (second order in dt).
            work += V * c.dt * (0.5 * (sigma_prev + c.stress())).cwiseProduct(D_prev).sum();
            sigma_prev = c.stress();
            D_prev = D;
          }
      c.L.setZero();
      c.run(1); // stress at the end of the last step of the cycle, no strain
      work += V * c.dt * (0.5 * (sigma_prev + c.stress())).cwiseProduct(D_prev).sum();
      sigma_prev = c.stress();
      D_prev.setZero();
      const double e = c.elastic_energy() + c.kinetic_energy();
      const double dissipation = work - (e - e_prev);
      min_dissipation = std::min(min_dissipation, dissipation);
      total_dissipation += dissipation;
      if (cycle >= 10)
        e_min = std::min(e_min, e), e_max = std::max(e_max, e);
      e_prev = e;
      work = 0.0;
    }
  std::cout << "cycles " << n_cycles << " E0 " << e_start << " E " << e_prev << " range [" << e_min << ", " << e_max
            << "] min diss " << min_dissipation << " total diss " << total_dissipation << " pairs " << c.pairs().size()
            << "/" << pairs0 << "\n";
  EXPECT_TRUE(all_finite(c));
  // The second law: no closed cycle may return more work than it received. The work sum is the
  // trapezoid rule, second order in dt, its error far below the measured dissipation of a
  // cycle (~0.2 of the stored energy at this amplitude), so the bound is zero itself.
  EXPECT_GT(min_dissipation, 0.0);
  EXPECT_GT(total_dissipation, 0.0);
  // No drift: at this amplitude (about the elastic strain of the contacts, p <D> / k_n ~ 1.5e-4)
  // the packing shakes down within a few cycles; afterwards the stored energy at zero strain
  // stays within 5 % of its initial value whatever the number of cycles.
  EXPECT_LT(e_max - e_min, 0.05 * e_start);
  EXPECT_LT(c.pairs().size(), 1.2 * pairs0);
}
} // namespace

// The viscous friction of eq. 2 integrated explicitly has a time step limit of its own,
// m_min / (14 gamma_t) (law::viscous_friction_time_step_limit), far below the springs' one for
// a large gamma_t. Just below it a packing at rest stays at rest; at three times it, forced, the
// contacts chatter at the Coulomb cap (this packing, with the preparation's local damping 0.7
// still on: 40 % of them at the cap, an unbalanced force ratio of 0.29; below the limit: none,
// 3e-7). Just above it the step is refused.
TEST(HardCases, ViscousFrictionChattersAboveItsTimeStepLimitWhichIsRefused)
{
  PeriodicCell base = loaded_packing();
  base.material.friction             = 0.4;
  base.material.tangential_law       = TangentialLaw::viscous_coulomb;
  base.material.tangential_viscosity = 0.5;
  const double m_min  = base.grains.min_mass();
  const double at_limit = law::viscous_friction_time_step_limit(0.5, m_min) / base.critical_time_step();
  ASSERT_LT(at_limit, 0.1) << "this gamma_t must make the viscous limit the binding one";
  {
    PeriodicCell c = base;
    EXPECT_NO_THROW(c.set_time_step_factor(0.999 * at_limit));
    const double dt = c.dt;
    EXPECT_THROW(c.set_time_step_factor(1.001 * at_limit), InputError);
    EXPECT_EQ(c.dt, dt) << "a refused time step factor must leave the cell as it was";
    EXPECT_NO_THROW(c.set_time_step_factor(1.001 * at_limit, /*force=*/true));
  }
  auto at_rest = [&](double factor) {
    PeriodicCell c = base;
    c.set_time_step_factor(factor, /*force=*/true);
    c.run(static_cast<std::int64_t>(2000.0 / factor)); // the same physical time for both
    EXPECT_TRUE(all_finite(c));
    return std::make_pair(double(c.n_sliding()) / std::max<std::int64_t>(c.n_contacts(), 1), c.unbalanced_force_ratio());
  };
  const auto [quiet_share, quiet_ufr] = at_rest(0.999 * at_limit);
  const auto [loud_share, loud_ufr]   = at_rest(3.0 * at_limit);
  std::cout << "at the limit: " << quiet_share << " of the contacts at the cap, ufr " << quiet_ufr
            << "; at 3x: " << loud_share << ", ufr " << loud_ufr << "\n";
  EXPECT_LT(quiet_share, 0.01);
  EXPECT_LT(quiet_ufr, 1e-3);
  EXPECT_GT(loud_share, 0.2);
  EXPECT_GT(loud_ufr, 0.1);
}

TEST(HardCases, DryCyclesDissipateAndDoNotDrift) { check_dry_cycles(200); }
TEST(HardCasesLong, DryThousandCyclesDissipateAndDoNotDrift) { check_dry_cycles(1000); }

// (f) Shear strain above 10 of a dense wet packing at constant normal stress. Unlike
// test_periodic_cell.cc, the list is compared with brute force between rebuilds, as the cell
// runs (no forced rebuild): every pair that can interact now (gap below the interaction range,
// i.e. in contact or within a bridge's reach) must be in the current list.
namespace
{
/// True when rebuild_neighbours() would change the lattice basis (a column has a component
/// along another of more than half that column's length).
bool reduction_pending(const Mat3 &h)
{
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      if (a != b && std::round(h.col(a).dot(h.col(b)) / h.col(b).squaredNorm()) != 0.0)
        return true;
  return false;
}

void check_large_shear(double gamma_total, double strain_per_step, int check_every)
{
  PeriodicCell c = wet_packing();
  Control ctl;
  for (int a = 0; a < 3; ++a)
    {
      ctl.stress_driven[a] = true;
      ctl.target_stress[a] = -1000.0;
    }
  ctl.max_rate = 1e-4 / c.dt;
  ctl.L(0, 1) = strain_per_step / c.dt;
  const double total = c.water.total;
  const auto n = static_cast<std::int64_t>(gamma_total / strain_per_step);
  int checks = 0, missing = 0, reductions = 0;
  std::int64_t rebuilds0 = c.n_rebuilds();
  for (std::int64_t k = 0; k < n; ++k)
    {
      apply_control(c, ctl);
      c.run(1);
      if (reduction_pending(c.h))
        {
          // The next rebuild will change the lattice basis (the cell has sheared by half a
          // period since the last change). Do it now, explicitly, and check that it changes
          // nothing physical: every bridge keeps its water and every tangential spring its
          // stretch, the histories having moved by key (i, j, n') to the new basis.
          std::int64_t bridges_before = 0;
          for (const auto &P : c.pairs())
            bridges_before += (P.state & Pair::has_bridge) != 0;
          const double water_before  = c.water_in_bridges();
          const double spring_before = c.elastic_energy();
          c.rebuild_neighbours();
          ++reductions;
          ASSERT_FALSE(reduction_pending(c.h));
          std::int64_t bridges_after = 0;
          for (const auto &P : c.pairs())
            bridges_after += (P.state & Pair::has_bridge) != 0;
          ASSERT_EQ(bridges_after, bridges_before) << "step " << k;
          // Round-off only: positions are wrapped by lattice vectors (|x| ~ 1e-2 m, eps 1e-16).
          ASSERT_NEAR(c.water_in_bridges(), water_before, 1e-12 * water_before) << "step " << k;
          ASSERT_NEAR(c.elastic_energy(), spring_before, 1e-6 * spring_before) << "step " << k;
        }
      if (k % check_every == check_every - 1)
        {
          ASSERT_TRUE(all_finite(c)) << "step " << k;
          const auto bf = brute_force_pairs(c, c.h, 2, c.interaction_range());
          const int m = missing_from_list(c, bf);
          missing += m;
          ++checks;
          ASSERT_EQ(m, 0) << "step " << k << ", shear strain " << c.strain(0, 1) * 2.0;

        }
    }
  std::cout << "gamma " << 2.0 * c.strain(0, 1) << " checks " << checks << " reductions " << reductions << " rebuilds " << c.n_rebuilds() - rebuilds0
            << " bridges " << c.n_bridges() << " p " << mean_pressure(c.stress()) << "\n";
  EXPECT_GT(2.0 * c.strain(0, 1), gamma_total * 0.999); // engineering shear strain, L_xy only
  EXPECT_GT(c.n_rebuilds() - rebuilds0 - reductions, 100); // automatic rebuilds, the explicit ones apart
  // One change of basis per unit of shear strain: every one exercised the history transfer.
  EXPECT_GE(reductions, static_cast<int>(gamma_total) - 1);
  EXPECT_LT(std::abs(c.water_in_bridges() + c.water.free - total), 1e-12 * total);
}
} // namespace

TEST(HardCases, ShearStrainAboveTenLosesNoPair) { check_large_shear(10.5, 1e-4, 1000); }
TEST(HardCasesLong, ShearStrainTwentyLosesNoPair) { check_large_shear(20.0, 3e-5, 200); }
