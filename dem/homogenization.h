// A periodic cell as a material point: the answer of a cell to a macroscopic
// displacement-gradient increment (stress, tangent, state), independent of any FE library.
// coupling/ wraps it behind the finite-element material-point contract.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>

#include "dem/control.h"

namespace meniscus::dem
{
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

/// W e with W = diag(1, 1, 1, 2, 2, 2): for Voigt vectors with tensor shears (the convention of
/// HomogenizedResponse::tangent), a : e = a . (W e), the shear components counting twice.
inline Vec6 energy_weighted(const Vec6 &e)
{
  return e.cwiseProduct((Vec6() << 1, 1, 1, 2, 2, 2).finished());
}

/// The size of an increment H by which apply_increment counts its DEM steps: both the inertial
/// number's rate and max_strain_per_step bound this measure per step.
enum class IncrementMeasure
{
  /// max_ij |H_ij|, rotation included (the default, and the measure of every figure measured
  /// until 2026-12-21). Not objective: a shear of amount g along a band at angle a to the axes
  /// counts g max(|cos a sin a|, cos^2 a, sin^2 a), from g/2 at 45 degrees to g along an axis.
  largest_component,
  /// max |eigenvalue| of sym(H), the largest principal strain: objective (the same for the same
  /// deformation in any frame), and blind to the rigid rotation, which the cell's lattice
  /// carries without dynamics (PeriodicCell::compute_forces sees only the stretching). Equal to
  /// the default for stretches along the axes; g/2 for a shear of amount g in any orientation.
  largest_principal_strain
};

/// Size of the increment H in the measure m [-].
double increment_size(const Mat3 &H, IncrementMeasure m);
/// The measure's name in parameter files: "largest component" or "largest principal strain".
const char *increment_measure_name(IncrementMeasure m);
/// The measure of that name; InputError naming `parameter`, the value and the names allowed.
IncrementMeasure increment_measure_from_name(const std::string &name, const std::string &parameter);

struct HomogenizationSettings
{
  /// Inertial number of the imposed deformation: sets the strain per step from
  /// rate = I sqrt(p / rho_s) / <D> [-], applied to the measure below.
  double inertial_number = 1e-3;
  /// What the rate and max_strain_per_step bound (see IncrementMeasure).
  IncrementMeasure increment_measure = IncrementMeasure::largest_component;
  /// Upper bound of the strain increment per time step whatever p is [-].
  double max_strain_per_step = 1e-5;
  /// An increment whose largest |component| exceeds this is refused with a RunError before
  /// any step [-]: a quasi-static cell is not driven through tens of percent of strain at
  /// once (the wild iterate of a failing Newton step would cost 1/max_strain_per_step steps
  /// per unit of it). Infinite by default.
  double max_increment_strain = std::numeric_limits<double>::infinity();
  /// At least this many steps per increment (even for a tiny increment) [-].
  std::int64_t min_steps = 20;
  /// Relaxation after the increment (window, tolerances, max steps). max_steps = 0: none.
  RelaxCriterion relax{0.02, 1e-2, 1.0, 100, 2000};
  /// Cundall non-viscous damping alpha [-] during the relaxation only. The increment itself
  /// always runs without it, whatever the cell's own local_damping (left over from a
  /// preparation): local damping is a device to reach equilibrium, not a law of the material.
  double relax_local_damping = 0.0;
  /// The same damping during the increment itself [-]; 0 (the default) keeps loading free of
  /// it. Not a material law: a robustness knob, for measuring what it costs in accuracy.
  double increment_local_damping = 0.0;
  /// Mass scaling during the update (default off): every grain is given the mass of the
  /// heaviest, m_max (rotational inertia 2/5 m_max r^2, every pair's dashpot recomputed for the
  /// restitution coefficient), so that the time step, set by the lightest grain, grows by
  /// sqrt(m_max / m_min); 'max_strain_per_step' grows with it, and the inertial number is taken
  /// with the scaled mean density. The equilibrium a relaxation reaches does not depend on the
  /// masses, only the path to it, so in the quasi-static regime the answer changes within the
  /// cell's own chaos while fewer steps reach it. The true masses, time step and dashpots are
  /// restored bit for bit after the update. Not for dynamics. Measured on a biaxial_512 cell
  /// (benchmarks/run.sh relaxation): 0.77x the DEM steps with the deviator 1.9 % RMS off the
  /// unscaled path's, against 1.7 % for a 1e-9 change of the time step. On the whole case it
  /// kept the pace alone and ran 1.42x faster with relaxation windows of 50 (peak deviator
  /// -1.55 %): examples/bvp/biaxial_512.prm, (j) and (k).
  bool mass_scaling = false;
  /// Below this many contacts per grain the network is considered lost and the fallback
  /// tangent is used [-].
  double min_coordination = 1.0;
  /// Fallback tangent: isotropic elasticity with Young's modulus fallback_modulus [Pa] and
  /// Poisson's ratio 0.2, small but non-singular, flagged in the output.
  double fallback_modulus = 1e4;
  /// PeriodicCell::max_grains of the cell during the update: 0, a cell flattened below its
  /// interaction cut-off fails (RunError); otherwise it is doubled along its thin lattice
  /// vector while it has at most this many grains / 2 [-].
  std::size_t max_grains = 0;
};

struct HomogenizedResponse
{
  Mat3         stress = Mat3::Zero();     ///< symmetrised, tension positive [Pa]
  Mat6         tangent = Mat6::Zero();    ///< d sigma / d eps in Voigt order xx yy zz yz xz xy, tensor shear strains [Pa]
  bool         fallback = false;          ///< tangent is the fallback: the network was lost, or the tangent was unusable (guard_tangent)
  std::int64_t steps = 0;                 ///< DEM steps of this update (increment + relaxation)
  std::int64_t relax_steps = 0;
  bool         relaxed = true;            ///< the equilibrium criterion was met
};

/// Drives `cell` through the displacement-gradient increment H (3x3, [-]) with L = H / (n dt),
/// then relaxes at fixed cell, and returns the homogenised response. Out-of-plane components
/// of a plane-strain H are zero, so they are held at zero.
HomogenizedResponse apply_increment(PeriodicCell &cell, const Mat3 &H, const HomogenizationSettings &s);

/// Contact-network stiffness of the current state (tension positive, Voigt as above):
///   C = (1/V) sum_c [ k_n (n (x) l) (x) (n (x) l) + k_t (P_t l) ... ]  (sticking contacts),
/// sliding contacts contribute their normal stiffness only, bridges at a distance their
/// -df_c/d(gap) along n. Symmetrised over (ij) and (kl).
Mat6 network_stiffness(const PeriodicCell &cell);

/// Rank-one secant correction of a tangent along a measured increment (the "good" Broyden
/// update, Dennis and More 1977, in the energy inner product <a, b> = a . W b with
/// W = diag(1, 1, 1, 2, 2, 2), i.e. a : b for Voigt vectors with tensor shears):
///   C' = C + (ds* - C e) (W e)^T / (e . W e),
/// so that C' e = ds* (the tangent reproduces the increment the cell has just run) while
/// C' x = C x for every x W-orthogonal to e (the directions not probed keep C).
/// ds* is ds with its component along e moved so that the directional stiffness
/// (e . W ds*) / (e . W e) lies within [floor, 1] times that of C: a noisy or softening
/// measurement never makes the operator singular or stiffer than C along e. Returns C unchanged
/// when |e| <= min_strain (the change of the cell is then its relaxation noise) or when C is
/// not positive along e. e: strain increment (tensor shears) [-]; ds: stress increment [Pa].
Mat6 secant_update(const Mat6 &C, const Vec6 &e, const Vec6 &ds, double floor = 0.02, double min_strain = 1e-7);

/// Fabric anisotropy a = sqrt(3/2 a':a') with a' = 15/2 dev(<n (x) n>) over contacts [-]
/// (second-order spherical-harmonic fit of the contact-normal density).
double fabric_anisotropy(const PeriodicCell &cell);

/// Isotropic elastic stiffness in the same Voigt convention [Pa].
Mat6 isotropic_stiffness(double young, double poisson);

/// Singular values of C, ascending [Pa].
Vec6 singular_values(const Mat6 &C);

/// Whether a tangent may go to the FE side: every entry finite, and not singular (its smallest
/// singular value above 1e-6 of its largest). An indefinite symmetric part is allowed: past a
/// peak the material softens, and the perturbation and secant tangents say so.
bool usable_tangent(const Mat6 &C);

/// The last line of every tangent kind before the FE side sees it: an unusable r.tangent (a
/// finite-difference tangent from probes that changed nothing, a secant correction gone
/// singular, NaN) is replaced by the fallback, isotropic with Young's modulus
/// max(fallback_modulus, 1e-3 * largest singular value of the rejected one when finite) [Pa] and
/// Poisson's ratio 0.2, and r.fallback is set. Returns whether it replaced the tangent.
bool guard_tangent(HomogenizedResponse &r, double fallback_modulus);
} // namespace meniscus::dem
