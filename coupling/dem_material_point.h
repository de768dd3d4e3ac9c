// A periodic capillary DEM cell behind the finite-element material-point contract.
//
// Trial/commit: the point keeps its committed cell untouched; every update() (each Newton
// iteration, each line-search trial) copies it and drives the copy through the increment
// measured from the committed state. commit() moves the accepted trial cell into place, so the
// accepted iteration is never recomputed; rollback() drops it.
#pragma once

#include <chrono>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>

#include "dem/homogenization.h"
#include "fem/material_point.h"

namespace meniscus::coupling
{
/// Which operator update() returns as the tangent.
enum class TangentKind
{
  network,        ///< contact-network stiffness (normal and tangential springs, bridge softening)
  scaled_network, ///< network stiffness times the measured secant ratio along the increment
  secant,         ///< network stiffness with a rank-one correction matching the increment (dem::secant_update)
  perturbation    ///< finite differences of extra cell runs (6 in 3D; costly, for checks)
};

struct DemPointSettings
{
  dem::HomogenizationSettings homogenization;
  TangentKind tangent = TangentKind::network;
  double perturbation = 1e-5; ///< strain of each finite-difference run [-]
  /// Exact shortcut (default on): an update whose increment equals, bit for bit, the increment
  /// of the answer the point holds returns that answer without running the cell. The DEM is
  /// deterministic, so the result is the one a rerun would give. The committed state counts as
  /// the answer to a zero increment: the first assembly of a load step (taken at the committed
  /// configuration, H = 0) returns the committed, relaxed stress instead of running 'minimum
  /// steps per update' plus a relaxation at zero strain.
  bool reuse_unchanged_increment = true;
  /// Approximation (default 0: off): when the increment differs from the one of the last DEM
  /// answer of this step by at most this strain (largest |component| of sym(H - H_a)) [-], the
  /// point answers sigma_a + C_a : sym(H - H_a) from that answer's tangent, flagged approximate.
  /// The problem re-checks before commit: a converged step with any approximate answer is
  /// re-assembled with exact updates only, and commits only if it is still converged, so every
  /// committed state is a DEM state.
  double tangent_answer_tolerance = 0.0;
  /// Step skipping, an approximation across load steps (default 0: off). A point may answer a
  /// whole load step from the tangent of its last DEM state, sigma_d + C_d : sym(G), where G is
  /// the displacement gradient accumulated since that state and e the largest |component| of
  /// sym(G), when
  ///  - e is at most this strain [-] (a small increment),
  ///  - the estimated error r e is at most `skip_error_tolerance`, and
  ///  - fewer than `max_skipped_steps` steps in a row were skipped (the forced re-check), and
  ///  - the point has not run the DEM yet in this step (an answer that switches between
  ///    tangent and DEM from one Newton iteration to the next stalls Newton).
  /// The error indicator of a DEM answer is |sigma - (sigma_d + C_d : sym(G))| / max(|sigma|,
  /// 1 Pa) (Frobenius norms): how far the tangent missed the step the DEM has just run; r is
  /// that miss per unit strain of the step. An elastic cell (no sliding, no bridge formed or
  /// broken) has a small r, a sliding one a large r: the indicator measures it directly instead
  /// of counting sliding contacts. It also holds the cell's relaxation noise, which makes r
  /// conservative for steps much smaller than the last DEM step.
  /// A skipped step is committed (the cell itself is not advanced: the next DEM run drives it
  /// through all of G, so the skipped strain is never lost). A forced re-check is a step that
  /// would have been skipped but for the count: its indicator is the error one more skipped
  /// answer would have had, and is reported.
  double skip_strain_tolerance = 0.0;
  double skip_error_tolerance  = 0.01; ///< [-], see skip_strain_tolerance
  int    max_skipped_steps     = 4;    ///< consecutive skipped load steps before a DEM re-check
  /// Cohesive-frictional surrogate (default 0: off), a second gate of step skipping that asks
  /// how far the point is from failure instead of how small its step is. The surrogate is
  /// linear elasticity about the last DEM state, sigma_d + C_d : sym(G) (the cell's own
  /// tangent), valid inside the Mohr-Coulomb surface of cohesion `surrogate_cohesion` and
  /// friction angle `surrogate_friction_angle`, which are calibrated from cell tests of the
  /// same cells (e.g. a biaxial or triaxial test at a few confining stresses). A point answers
  /// a whole load step from it when the mobilised strength f (fem::mohr_coulomb_mobilisation)
  /// of both its last DEM stress and the surrogate's answer is at most this ratio [-] in
  /// (0, 1), and the estimated error r e is at most `skip_error_tolerance` (the surrogate's
  /// elasticity is the cell's tangent; what it lifts is the strain limit
  /// `skip_strain_tolerance`), under the same rules as the strain gate: not before the point's
  /// first DEM answer, not after a DEM run in the step, at most `max_skipped_steps` in a row,
  /// never in a wetting or drying step. Approaching failure
  /// (f above the ratio) switches the point to the DEM; the VTU fields `mobilised_strength`
  /// and `ran_dem` show which points ran it.
  double surrogate_yield_ratio    = 0.0;
  double surrogate_cohesion       = 0.0; ///< c of the surrogate's yield surface [Pa]
  double surrogate_friction_angle = 0.0; ///< phi of the surrogate's yield surface [rad]
  /// What cost() measures for load balancing. false (default): the DEM work of the point's
  /// runs in the last converged step, sum over runs of steps * (grains + interacting pairs at
  /// the run's end),
  /// the operations the force loop and the integration do; a count, so the same run
  /// repartitions the same way every time and stays reproducible bit for bit. true: their
  /// measured wall time [s], which follows the machine (other loads, caches) but differs from
  /// run to run, and with it the partitions and the round-off of every later answer.
  bool balance_by_wall_time = false;
};

class DemMaterialPoint : public fem::MaterialPoint
{
public:
  /// `water_content_at` is w(t) at this point [-] as a function of the pseudo-time (wetting and
  /// drying stages); empty: the cell keeps the water content it was given.
  DemMaterialPoint(std::shared_ptr<const DemPointSettings> settings, dem::PeriodicCell cell,
                   std::function<double(double t)> water_content_at = {});

  fem::MaterialResponse update(const fem::Tensor<2, 3> &displacement_gradient_increment) override;
  void commit() override;
  void rollback() override;
  fem::SymmetricTensor<2, 3> stress() const override;
  void pack(std::vector<char> &buffer) const override;
  void unpack(const std::vector<char> &buffer, std::size_t &position) override;
  /// DEM work (or wall time [s], see DemPointSettings::balance_by_wall_time) of the runs of
  /// this point during the last converged load step, including the Newton iterations that
  /// were not accepted; 0 before the first one.
  double cost() const override;
  /// Only the in-step tangent answers; a skipped step (see DemPointSettings) is committed.
  bool approximate() const override { return trial_ok_ && trial_approximate_; }
  void set_exact(bool exact) override { exact_only_ = exact; }
  /// Also evaluates the water content at t here: update() may run on several threads, and
  /// the water function (a parsed expression with its own time) is shared by all points.
  void set_time(double t) override;
  std::vector<std::string> field_names() const override;
  std::vector<double> field_values() const override;
  std::unique_ptr<fem::MaterialPoint> clone() const override;
  /// The committed cell's grains (prefix + "grains" + suffix) and contact and bridge network
  /// (prefix + "network" + suffix) as VTU, its grains' centroid moved to `position` [m].
  bool write_snapshot(const std::string &prefix, const std::string &suffix,
                      const std::array<double, 3> &position) const override;

  const dem::PeriodicCell &committed_cell() const { return committed_; }
  /// The cell of the last DEM run of this step (meaningful after an update that ran the DEM).
  const dem::PeriodicCell &trial_cell() const { return trial_; }
  const dem::HomogenizedResponse &last_response() const { return trial_ok_ ? trial_response_ : committed_response_; }

private:
  /// ran_dem: whether r is a DEM answer (1 in the VTU field ran_dem) or a skipped step's (0).
  std::vector<double> fields_of(const dem::PeriodicCell &c, const dem::HomogenizedResponse &r, double wall,
                                bool ran_dem) const;
  /// Makes `response` the trial answer to increment h without a DEM run (a reused answer, or
  /// one from the tangent when `approximate`); trial_ keeps its cell.
  void set_trial_without_dem(const dem::HomogenizedResponse &response, double alpha, const dem::Mat3 &h,
                             bool is_committed, bool approximate);

  /// Displacement gradient from the committed cell to the configuration after increment h of
  /// this step: (I + h)(I + P) - I, with P the strain of skipped steps.
  dem::Mat3 from_cell(const dem::Mat3 &h) const;
  /// sigma_d + C_d : sym(G): the answer of the committed cell's tangent to G.
  dem::Mat3 tangent_prediction(const dem::Mat3 &G) const;
  /// Whether strain, error estimate and network allow answering G from the tangent (the
  /// count of steps skipped in a row aside).
  bool skip_gate_open(const dem::Mat3 &G) const;
  /// The error estimate both gates share: a network (no fallback) and indicator_rate_ * e at
  /// most DemPointSettings::skip_error_tolerance, e the largest strain of G.
  bool estimate_within_tolerance(const dem::Mat3 &G) const;
  /// Whether the surrogate may answer G: both the last DEM stress and the answer to G are
  /// far enough inside the yield surface (DemPointSettings::surrogate_yield_ratio).
  bool surrogate_gate_open(const dem::Mat3 &G) const;
  /// Mobilised Mohr-Coulomb strength of a stress for the surrogate's c and phi [-].
  double mobilisation(const dem::Mat3 &stress) const;

  /// Water content the trial state must have at time_ [-].
  double target_water_content() const;
  /// The committed cell as the start of a trial, with water content w (the bridges rescaled at
  /// the committed structure, as dem::PeriodicCell::set_water_content does).
  dem::PeriodicCell trial_start(double w) const;

  std::shared_ptr<const DemPointSettings> settings_;
  std::function<double(double)> water_content_at_;
  double                    time_ = 0.0;
  /// water_content_at_(time_), evaluated by set_time() (and at t = 0 by the constructor) [-].
  double                    water_at_time_ = 0.0;
  /// Pseudo-times of the trial answer and of the exact answer: an answer is reused only at its
  /// own time (the water content may differ at another).
  double                    trial_time_ = 0.0, exact_time_ = 0.0;
  dem::PeriodicCell         committed_, trial_;
  /// committed_response_ is the answer at the committed configuration; cell_response_ is the
  /// DEM answer of the committed cell, which differ when steps were skipped (pending_ != 0).
  dem::HomogenizedResponse  committed_response_, trial_response_, cell_response_;
  /// Displacement gradient of the skipped steps since the committed cell's state [-].
  dem::Mat3                 pending_ = dem::Mat3::Zero();
  int                       skipped_in_a_row_ = 0;
  /// Error indicator of the last committed DEM answer (infinite before the first one); whether
  /// the trial skips its step (no DEM run).
  double                    indicator_ = std::numeric_limits<double>::infinity();
  /// indicator_ per unit strain of its step [-] (infinite before the first DEM answer).
  double                    indicator_rate_ = std::numeric_limits<double>::infinity();
  bool                      trial_skipped_ = false;
  /// The trial ran the DEM only because the point had skipped 'maximum skipped steps' in a row.
  bool                      trial_forced_recheck_ = false;
  /// A DEM run happened since the last commit or rollback: no skipping for the rest of the step.
  bool                      ran_dem_this_step_ = false;
  bool                      trial_ok_ = false;
  /// Secant ratio alpha = (d sigma : d eps) / (d eps : C : d eps) of the last update: the
  /// network stiffness C is the affine, unrelaxed response; relaxation and sliding make the
  /// packing softer, by a factor that this ratio measures along the actual increment.
  double                    committed_alpha_ = 1.0, trial_alpha_ = 1.0;
  double                    committed_wall_ = 0.0, trial_wall_ = 0.0;
  /// Increment of the trial answer (from the committed state); meaningful while trial_ok_.
  dem::Mat3                 trial_H_ = dem::Mat3::Zero();
  /// The trial answer is the committed state itself (zero increment reused): commit keeps it.
  bool                      trial_is_committed_ = false;
  /// The trial answer came from the tangent of the exact answer below (no DEM run).
  bool                      trial_approximate_ = false;
  bool                      exact_only_ = false;
  /// The last exact (DEM) answer of this step, the base of tangent answers; its cell is trial_
  /// (only a DEM run or commit() changes trial_).
  dem::Mat3                 exact_H_ = dem::Mat3::Zero();
  dem::HomogenizedResponse  exact_response_;
  bool                      exact_ok_ = false;
  double                    exact_alpha_ = 1.0;
  /// DEM wall time accumulated since the last commit, and that of the last converged step [s].
  double                    step_dem_wall_ = 0.0, committed_cost_ = 0.0;
  /// The same as DEM work, steps * (grains + interacting pairs) [-].
  double                    step_dem_work_ = 0.0, committed_work_ = 0.0;
  /// Per-point counts since the start (output fields): DEM runs, reused, tangent answers.
  double                    n_dem_runs_ = 0, n_reused_ = 0, n_tangent_answers_ = 0, n_skipped_steps_ = 0;
};

/// Cost record of every DEM update on this process: wall time [s] and DEM steps of each
/// update() call, for the summary's cost figures. Updates on several threads record under
/// `mutex` (DemMaterialPoint does); the figures are read once the updates are done.
struct DemUpdateStats
{
  std::mutex          mutex;
  std::vector<double> wall_s; ///< one entry per DEM run (cell update)
  std::vector<double> steps;
  std::vector<double> relax_steps;  ///< relaxation steps of each DEM run (part of `steps`)
  std::int64_t unrelaxed = 0;       ///< DEM runs whose relaxation ended at 'maximum relax steps'
  std::int64_t reused = 0;          ///< updates answered by reuse (no DEM run, exact)
  std::int64_t tangent_answers = 0; ///< updates answered from the tangent (approximate)
  std::int64_t skipping_answers = 0; ///< updates answered by step skipping (either gate)
  std::int64_t surrogate_answers = 0; ///< of which the surrogate's gate alone allowed
  std::int64_t skipped_steps = 0;    ///< committed point-steps that ran no DEM (skipped)
  std::int64_t rechecks = 0;         ///< committed DEM answers that followed skipped steps
  /// Error indicator of each forced re-check: a step skipped but for the count of steps
  /// skipped in a row, i.e. the measured error of one more skipped answer.
  std::vector<double> recheck_errors;
  /// Most grains of any cell after a DEM run: above the packing's size when a flattened cell
  /// was replicated (dem::PeriodicCell::max_grains).
  std::size_t largest_cell_grains = 0;
};
DemUpdateStats &dem_update_stats();

/// Conversions between the DEM engine's Eigen types and deal.II tensors.
dem::Mat3 to_eigen(const fem::Tensor<2, 3> &t);
fem::SymmetricTensor<2, 3> to_symmetric_tensor(const dem::Mat3 &m);
/// Voigt (xx yy zz yz xz xy, tensor shear strains) to a minor-symmetric 4th-order tensor.
fem::SymmetricTensor<4, 3> to_symmetric_tensor(const dem::Mat6 &c);
} // namespace meniscus::coupling
