// Loading control of a periodic cell: each of the 6 symmetric strain components is either
// strain-rate driven or stress driven (servo), the spin is always prescribed. Isotropic,
// oedometric, triaxial, simple shear at constant normal stress and fully strain-driven paths
// are all this one mechanism.
#pragma once

#include <array>
#include <vector>

#include "dem/cell.h"

namespace meniscus::dem
{
/// Voigt order used everywhere in dem/: xx yy zz yz xz xy.
constexpr int voigt_i[6] = {0, 1, 2, 1, 0, 0};
constexpr int voigt_j[6] = {0, 1, 2, 2, 2, 1};

struct Control
{
  /// Velocity gradient for the strain-driven components [1/s]; its skew part is the spin.
  Mat3 L = Mat3::Zero();
  /// Stress-driven components (Voigt) and their targets, tension positive [Pa].
  std::array<bool, 6>   stress_driven{};
  std::array<double, 6> target_stress{};
  /// Servo: each step corrects `gain` times the strain increment that would cancel the stress
  /// error if the packing answered with its affine normal-contact stiffness E_a:
  ///   d_eps_a = gain (sigma*_a - sigma_a) / E_a  (halved for shear: both L_ij and L_ji move),
  /// capped at `max_rate` [1/s]. With no contact (E = 0) the cell moves at the capped rate.
  double gain     = 0.2;
  double max_rate = 1.0;

  bool any_stress_driven() const
  {
    for (bool b : stress_driven)
      if (b)
        return true;
    return false;
  }
};

/// Sets cell.L for the next step from the control and the cell's last stress.
void apply_control(PeriodicCell &cell, const Control &control);

/// Equilibrium criterion of relaxation stages, both in absolute values:
///   unbalanced force ratio <= ufr_tolerance, and
///   max_ab |sigma_ab(t) - sigma_ab(t - window)| <= stress_tolerance * max(|p|, p_floor),
/// tested every `check_interval` steps (0: every `window` steps), the first time one window
/// after the start. A check interval shorter than the window keeps the criterion (the change
/// over a whole window) and only tests it more often: a relaxation that meets it after 1.25
/// windows stops there instead of at 2.
struct RelaxCriterion
{
  double       ufr_tolerance    = 1e-2;
  double       stress_tolerance = 1e-3;
  double       p_floor          = 1.0;     ///< [Pa]
  std::int64_t window           = 200;     ///< [steps]
  std::int64_t max_steps        = 2000000;
  std::int64_t check_interval   = 0;       ///< [steps], a divisor of window; 0: the window
};

/// Throws InputError unless window >= 1 and check_interval is 0 or a divisor of it.
void check_relax_criterion(const RelaxCriterion &criterion);

/// Applies a RelaxCriterion along one relaxation: run interval() steps, then sample(); stop when
/// sample() returns true or steps() reaches the criterion's max_steps. Keeps the last
/// window / interval samples (the start until one window has passed).
class RelaxMonitor
{
public:
  /// Throws InputError (check_relax_criterion) on a bad criterion.
  RelaxMonitor(const RelaxCriterion &criterion, const Mat3 &stress_at_start);
  /// DEM steps to run before the next sample() [steps].
  std::int64_t interval() const { return interval_; }
  /// DEM steps sampled so far [steps].
  std::int64_t steps() const { return steps_; }
  /// True while the relaxation may go on (steps() below max_steps).
  bool running() const { return steps_ < criterion_.max_steps; }
  /// Records the stress and unbalanced force ratio after interval() more steps; true when the
  /// criterion holds (never before one whole window).
  bool sample(const Mat3 &stress, double unbalanced_force_ratio);

private:
  RelaxCriterion    criterion_;
  std::int64_t      interval_ = 0, steps_ = 0;
  std::vector<Mat3> ring_; ///< the stresses of the last window, oldest at next_
  std::size_t       next_ = 0;
};

/// Mean pressure, compression positive [Pa]: p = -tr(sigma)/3.
inline double mean_pressure(const Mat3 &s) { return -s.trace() / 3.0; }
/// Deviatoric stress q = sqrt(3/2 s':s') [Pa].
double deviatoric_stress(const Mat3 &s);
/// Inertial number I = gamma_dot <D> sqrt(rho_s / p), gamma_dot = sqrt(2 D:D) of the applied
/// velocity gradient; p floored at 1e-12 Pa.
double inertial_number(const PeriodicCell &cell, double mean_diameter);
} // namespace meniscus::dem
