// Quasi-static equilibrium div(sigma) + b = 0 (b = rho g plus any body force), small strain,
// plane strain (dim = 2) or 3D, on a p4est-distributed mesh with Trilinos linear algebra.
//
// Kinematics. Every quadrature point receives the displacement-gradient increment
// H = d(u - u_committed)/dX from the last committed (converged) configuration, as a 3x3 tensor, and
// the material turns it into a stress. Small strain is the special case where the material uses
// sym(H) and the mesh never moves. An updated-Lagrangian finite-strain version follows without a
// rewrite: the material reads the incremental deformation gradient dF = I + H and returns Cauchy
// stress; the problem moves the mesh by the committed displacement at commit() (the reference of
// the next step is the current configuration, so H keeps its meaning) and adds the geometric
// stiffness grad(N_a) . sigma . grad(N_b) to the cell matrix. Nothing at the material interface
// changes.
//
// Load program. Every load (prescribed displacement, traction, body force) is a function of one
// load time s; the problem advances a pseudo-time t in [0, end_time] with adaptive steps, and
// s = load_time(t) (the identity unless the problem says otherwise). A map that holds s while t
// runs keeps the boundary loads where they are while a material property follows t (a wetting
// stage of DEM cells, MaterialPoint::set_time); one that decreases unloads.
#pragma once

#include <deal.II/base/conditional_ostream.h>
#include <deal.II/base/index_set.h>
#include <deal.II/base/point.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/quadrature_point_data.h>
#include <deal.II/base/tensor.h>
#include <deal.II/base/timer.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fem/material_point.h"

namespace meniscus::fem
{
using dealii::Point;
using dealii::types::boundary_id;

/// u_component = value(x, t) [m] on the faces with this boundary id.
template <int dim>
struct DisplacementCondition
{
  boundary_id  boundary;
  unsigned int component;
  std::function<double(const Point<dim> &, double t)> value;
  /// The condition applies for t > active_after only, and then prescribes the displacement
  /// reached at activation plus `value` (a rigid footing pushed from the surface that gravity has
  /// already settled). The default makes it active always, with absolute values.
  double active_after = -std::numeric_limits<double>::infinity();
  /// If set, only the dofs of `boundary` whose support point satisfies it are constrained (a
  /// point or line support, e.g. the bottom centre of a full specimen between smooth platens,
  /// which removes the rigid sliding of the sample without restraining the platen). setup()
  /// refuses (std::invalid_argument) a condition that selects no dof at all.
  std::function<bool(const Point<dim> &)> where;
};

/// Surface traction [Pa] on the faces with this boundary id; receives the outward unit normal,
/// so a pressure p is `-p * normal`.
template <int dim>
struct TractionCondition
{
  boundary_id boundary;
  std::function<Tensor<1, dim>(const Point<dim> &, const Tensor<1, dim> &normal, double t)> traction;
};

/// Everything that defines one boundary-value problem.
template <int dim>
struct BoundaryValueProblem
{
  std::string                                               name;
  std::function<void(dealii::parallel::distributed::Triangulation<dim> &)> make_mesh;
  std::vector<DisplacementCondition<dim>>                   displacements;
  std::vector<TractionCondition<dim>>                       tractions;
  /// Body force per unit volume [N/m^3] (density times gravity, ramped as the program wants).
  std::function<Tensor<1, dim>(const Point<dim> &, double t)> body_force;
  MaterialFactory<dim>                                      material;
  double                                                    end_time = 1.0; ///< pseudo-time [-]
  /// s(t), the load time at which the loads above are evaluated; empty: s = t.
  std::function<double(double t)>                           load_time;
  /// Pseudo-times a load step must end on (the corners of a piecewise-linear load_time, where
  /// loading turns into holding or unloading), increasing [-].
  std::vector<double>                                       breakpoints;
  /// Load times s where a load of the problem changes its rate (the end of a stage, e.g.
  /// confinement, then compression from s = 1) [-]: a step's predictor never extrapolates
  /// across one (LoadStepping::extrapolate).
  std::vector<double>                                       stage_corners;
};

/// Newton-Raphson. Convergence on the residual force of the free degrees of freedom:
///   ||r||_2 <= max(absolute_tolerance, relative_tolerance * ||f_int||_2),
/// where f_int is the internal-force vector over all dofs (it contains the reactions, hence the
/// force scale of displacement-driven problems too).
struct NewtonSettings
{
  enum class Tangent
  {
    consistent,  ///< full Newton: the tangent of every material update
    step_initial ///< modified Newton: the tangent of the first iteration of each step is kept
  };
  unsigned int max_iterations            = 20;
  double       relative_tolerance        = 1e-8;
  double       absolute_tolerance        = 1e-9; ///< [N] (N/m in plane strain)
  Tangent      tangent                   = Tangent::consistent;
  bool         line_search               = true;
  unsigned int max_line_search_steps     = 6;
  /// Anderson acceleration of the Newton iteration (fem/anderson.h): how many previous steps
  /// the extrapolation uses; 0: plain Newton. For approximate tangents (DEM cells), whose
  /// Newton converges only linearly.
  unsigned int acceleration_memory       = 0;
  /// Acceptance at the noise floor (default 0: off) [-]. The answers of some materials carry
  /// noise (DEM cells relaxed to a tolerance), which puts a floor under ||r|| that no tangent
  /// gets below. A step whose iteration reduced ||r|| by less than stagnation_gain (stagnation) while
  /// ||r|| <= stagnation_tolerance * ||f_int|| is accepted: the imbalance it leaves is part of
  /// the next step's residual (equilibrium correction), so it does not accumulate. Residuals
  /// under that bound never start the line search either: a rise there is noise, not
  /// divergence, and backtracking would only spend material updates. Counted in RunResult.
  double       stagnation_tolerance      = 0.0;
  /// Relative reduction of ||r|| below which an iteration counts as stagnating [-] (0.1: it
  /// gained less than 10 %).
  double       stagnation_gain           = 0.1;
  /// Iteration budget per step (default 0: off) [-]. From this iteration on, an iterate with
  /// ||r|| <= stagnation_tolerance * ||f_int|| is accepted whether or not Newton has stagnated;
  /// one above the bound iterates on as usual. 1 is the incremental scheme with equilibrium
  /// correction (e.g. Crisfield, Non-linear Finite Element Analysis of Solids and Structures,
  /// vol. 1, sec. 9.3): one material update per step, whose imbalance the next step's residual
  /// takes up. For materials whose every update is expensive (DEM cells): the error it brings
  /// is measured, not bounded a priori (benchmarks/results/biaxial_512*.json).
  unsigned int accept_after_iterations   = 0;
  /// Trust region on the strain of an iterate (default 0: off) [-]. Before an iterate is
  /// assembled, the largest component of its displacement-gradient increment from the
  /// committed state, max |grad(u - u_committed)| over the Gauss points (strain and rotation:
  /// the measure of DEM cells' 'maximum strain per update'), is evaluated (no material update);
  /// above this bound the Newton update is halved until it is within it (at most 30 times).
  /// This holds for every update of a step, the first included; the prescribed displacements
  /// of the first are applied whole (only the free dofs are halved), so a bound below the
  /// strain they impose leaves the step to be cut back. For materials to which an unreasonable
  /// strain costs a failure or a long update (DEM cells: 'maximum strain per update'): solved
  /// with a near-singular tangent, an update can ask one point for a strain far beyond the
  /// step's, typically the first update after a step accepted with an imbalance (at the noise
  /// floor), and the whole step is then cut back. Counted in RunResult::limited_iterates.
  double       max_iterate_strain        = 0.0;
};

/// Adaptive pseudo-time stepping: halve (cut-back) on non-convergence, grow after easy steps.
struct LoadStepping
{
  double       initial_step    = 0.05;
  double       minimum_step    = 1e-4;
  double       maximum_step    = 0.1;
  double       growth_factor   = 1.5;  ///< applied after a step that took <= easy_iterations
  double       cutback_factor  = 0.5;
  unsigned int easy_iterations = 4;
  /// Start each step's Newton iteration from the previous step's displacement increment,
  /// scaled to the new step length, with the prescribed values put in place (linear
  /// extrapolation, as Abaqus/Standard does by default), instead of from the tangent's
  /// prediction at the committed state. Not across a corner of the load program (a reversal)
  /// or a stage corner of the problem, nor after a checkpoint or a repartition (a restarted run has no previous increment, and
  /// the uninterrupted run must take the same path).
  bool         extrapolate     = false;
};

struct LinearSolverSettings
{
  enum class Type
  {
    direct,   ///< Amesos KLU (small problems)
    cg_amg,   ///< CG + ML AMG (symmetric tangent: linear elasticity, associated flow)
    gmres_amg ///< GMRES + ML AMG (any tangent)
  };
  Type         type               = Type::direct;
  double       relative_tolerance = 1e-10;
  unsigned int max_iterations     = 5000;
};

struct OutputSettings
{
  std::string  directory;            ///< empty: no files
  std::string  base_name = "solution";
  unsigned int interval  = 0;        ///< VTU every n converged steps, 0: final state only
  bool         write_vtu = true;
  bool         verbose   = true;     ///< per-step lines on rank 0
  /// With every mesh VTU, a VTU of the quadrature points (<base_name>_gauss_points_NNNNN),
  /// each a vertex with its own stress, strain and material fields (the mesh carries their
  /// cell averages).
  bool         gauss_points = true;
  /// Points [m] whose nearest quadrature point writes a snapshot of its material's internal
  /// state (MaterialPoint::write_snapshot) at each of snapshot_steps (converged load steps
  /// counted from the start of the run, restarts included; 0: the initial state).
  std::vector<std::array<double, 3>> snapshot_points;
  std::vector<unsigned int>          snapshot_steps;
};

struct RunResult
{
  bool         completed = false; ///< reached end_time
  double       final_time = 0.0;  ///< last converged pseudo-time
  unsigned int steps = 0, cutbacks = 0, newton_iterations = 0;
  /// Converged steps whose convergence had to be confirmed by an assembly with exact material
  /// updates (some point had answered approximately), and how many of those confirmations failed.
  unsigned int exact_rechecks = 0, failed_rechecks = 0;
  /// Steps accepted at the noise floor (NewtonSettings::stagnation_tolerance) and the largest
  /// ||r|| / ||f_int|| among them.
  unsigned int steps_accepted_at_stagnation = 0;
  double       largest_accepted_residual    = 0.0;
  /// Iterates abandoned because a material point could not represent its increment
  /// (TrialStateError); each one cut its step back.
  unsigned int failed_material_updates = 0;
  /// Newton updates scaled down by the trust region (NewtonSettings::max_iterate_strain).
  unsigned int limited_iterates = 0;
  std::string  stop_reason;
};

/// FE_Q of `degree` for every displacement component, Gauss quadrature with `quadrature_points`
/// per direction (0: degree + 1, full integration). One rule for the whole problem, stored once.
/// Reduced integration (degree points) relieves the volumetric locking of nearly incompressible
/// plastic flow, at the price of zero-energy modes that the supports must suppress.
struct FiniteElementSettings
{
  FiniteElementSettings(unsigned int degree = 2, unsigned int quadrature_points = 0)
    : degree(degree)
    , quadrature_points(quadrature_points == 0 ? degree + 1 : quadrature_points)
  {}
  unsigned int degree;
  unsigned int quadrature_points;
};

/// Version of the checkpoint file layout written by this build (QuasiStaticProblem::
/// save_checkpoint); bump it whenever the layout or a material's pack() format changes.
constexpr std::uint32_t checkpoint_format_version = 4; // 3: DEM points carry step skipping; 4: their cells in binary

/// A checkpoint of another format version: refused, never read as if it were ours.
struct CheckpointVersionError : std::runtime_error
{
  using std::runtime_error::runtime_error;
};

template <int dim>
class QuasiStaticProblem
{
public:
  QuasiStaticProblem(const MPI_Comm communicator, BoundaryValueProblem<dim> problem, FiniteElementSettings element,
                     NewtonSettings newton = {}, LoadStepping stepping = {},
                     LinearSolverSettings solver = {}, OutputSettings output = {});
  ~QuasiStaticProblem();

  /// Mesh, dofs, matrices, material points. Called by run() if not done yet.
  void setup();
  /// Advance from the current time to end_time.
  RunResult run();
  /// One step to time t_new from the committed state; true if Newton converged (then committed).
  bool solve_step(double t_new);

  /// The load time s(t) of the problem's load program at pseudo-time t [-].
  double load_time(double t) const { return problem_.load_time ? problem_.load_time(t) : t; }

  /// Called after each converged step (history rows).
  std::function<void(double t)> on_step;
  /// Called once when the run stops because the step fell below the minimum (e.g. a last
  /// checkpoint at the limit load).
  std::function<void(double t)> checkpoint_hook;
  /// Asked after every converged step (after on_step); true stops the run there, cleanly (a
  /// wall-time budget). Must return the same on every rank.
  std::function<bool()> stop_requested;

  // --- results, all collective (call on every rank) ---
  /// Sum of (f_int - f_ext) over the dofs of `boundary` [N] (N/m in plane strain): the force the
  /// supports there exert on the body (a platen pushing down gives a negative vertical value).
  Tensor<1, dim> reaction(boundary_id boundary) const;
  /// Volume average of stress (tension positive) and strain over the mesh, 3x3 [Pa], [-].
  SymmetricTensor<2, 3> average_stress() const;
  SymmetricTensor<2, 3> average_strain() const;
  /// |f_ext - f_int| / |f_int| of the committed state under the loads at t, over the free dofs
  /// [-] (0 if both vanish): how far a prestressed initial state (DEM cells prepared in place)
  /// is from equilibrium. The material points answer a zero increment (a DEM point with
  /// 'reuse unchanged increment' returns its committed state without running). Collective.
  double out_of_balance(double t);
  /// Largest |u_component| over the dofs on `boundary` [m].
  double max_abs_displacement(boundary_id boundary, unsigned int component) const;
  /// Error of the displacement against an exact field, L2 [m] and H1 seminorm [-].
  std::pair<double, double> displacement_error(const std::function<Tensor<1, dim>(const Point<dim> &)> &exact) const;
  double displacement_l2_norm() const;
  /// Writes VTU (PVTU if parallel) of the committed state and adds it to the PVD record (and
  /// the quadrature points' VTU, OutputSettings::gauss_points).
  void write_output(unsigned int step);
  void write_gauss_points(unsigned int step);
  /// The snapshots of OutputSettings::snapshot_points if `step` is one of its snapshot_steps.
  void write_snapshots(unsigned int step);
  /// MaterialPoint::field_names() of the problem's material (empty on a rank without cells).
  std::vector<std::string> material_field_names() const;
  /// Packs the committed state of every material point of a locally owned cell.
  void pack_cell_state(const typename dealii::Triangulation<dim>::cell_iterator &cell,
                       std::vector<char> &buffer) const;
  void unpack_cell_state(const typename dealii::Triangulation<dim>::cell_iterator &cell,
                         const std::vector<char> &buffer, std::size_t &position);

  // --- cost-based load balancing (between load steps, on committed states only) ---
  /// Sum of MaterialPoint::cost() over the points of a locally owned cell.
  double cell_cost(const typename dealii::Triangulation<dim>::cell_iterator &cell) const;
  /// Largest over mean of the ranks' summed cell costs (1: balanced). Collective.
  double imbalance() const;
  /// Partition weight of every locally owned cell (by CellId string) from the measured costs.
  std::map<std::string, unsigned int> cost_weights() const;
  /// Repartitions the p4est mesh with these weights (of the locally owned cells): every cell's
  /// material-point states move with it (pack/unpack through the triangulation's data
  /// attachment), the committed displacement and the activation offsets through
  /// SolutionTransfer; dofs, matrix and vectors are rebuilt. Collective; committed state only.
  void repartition(const std::map<std::string, unsigned int> &weights);
  /// Repartitions by the measured costs if imbalance() exceeds `threshold`; if the new cut turns
  /// out worse than the old one (p4est's cut with few heavy cells can overshoot), the old
  /// partition is restored. Returns whether a new partition was kept. No-op on one rank.
  /// Collective.
  bool balance_load(double threshold);
  struct BalanceRecord
  {
    double time, imbalance_before, imbalance_after;
  };
  const std::vector<BalanceRecord> &balance_log() const { return balance_log_; }

  /// Checkpoint of the committed state, one file per rank (`stem.RANK.checkpoint`, written
  /// atomically): a header with the format version, the number of ranks, the payload size and
  /// an FNV-1a 64-bit checksum of the payload; the payload holds the pseudo-time, the converged
  /// step count and, per locally owned cell (by CellId), its partition weight, its committed
  /// dof values, activation offsets and every material point's state (MaterialPoint::pack).
  /// Cell-wise records make the files independent of the partition: a checkpoint written after
  /// a repartition, or on another number of ranks, restores on any. Collective.
  void save_checkpoint(const std::string &stem) const;
  /// Checks every rank file of a checkpoint (present, header, version, size, checksum) without
  /// changing anything. Returns an empty string if it is sound, else why not (naming the file).
  /// Throws CheckpointVersionError for a file of another format version. Collective.
  std::string verify_checkpoint(const std::string &stem) const;
  /// Restores a checkpoint written by save_checkpoint() for the same problem and mesh on any
  /// number of ranks; if it was written under a cost-weighted partition, that partition is
  /// recreated first (same weights, same p4est partition, same assembly order). Sets up the
  /// problem if needed. Collective. Throws std::runtime_error if the files are missing, damaged
  /// or do not match, CheckpointVersionError for another format version.
  void load_checkpoint(const std::string &stem);
  /// Converged load steps since the start of the run, restored by load_checkpoint().
  unsigned int steps_done() const { return steps_done_; }

  double                                                 time() const { return time_; }
  dealii::types::global_dof_index                        n_dofs() const;
  /// ||r|| of every Newton iteration of every converged step (first entry after the first solve).
  const std::vector<std::vector<double>>                &residual_history() const { return residual_history_; }
  const dealii::parallel::distributed::Triangulation<dim> &triangulation() const { return triangulation_; }
  dealii::TimerOutput                                   &timer() { return timer_; }
  /// Wall time of this rank in the assemblies' parallel part [s]: waiting at a barrier for the
  /// slowest rank to finish its material updates, and the communication after it (compressing
  /// the matrix and vectors, the failure reduction, the norms).
  struct ParallelTimes
  {
    double waiting = 0.0, communication = 0.0;
    /// Summed over this rank's material-update threads: the time they waited for the last
    /// one of an assembly to finish [s] (0 with one thread).
    double idle_threads = 0.0;
  };
  const ParallelTimes &parallel_times() const { return parallel_times_; }
  const LoadStepping                                    &stepping() const { return stepping_; }

  /// Threads that run this rank's material updates in each assembly (default 1) [-]. The
  /// updates of different points must then be safe to run at the same time (MaterialPoint),
  /// and each thread needs a core of its own: with MPI, ranks x threads <= cores, and the
  /// ranks not bound to one core each (Open MPI: 'mpiexec --bind-to none'). The assembly
  /// sums in cell order whatever the count, so the results do not depend on it (bitwise).
  void         set_material_threads(unsigned int threads) { material_threads_ = std::max(1u, threads); }
  unsigned int material_threads() const { return material_threads_; }

private:
  struct QuadraturePointData
  {
    std::unique_ptr<MaterialPoint> material;
    SymmetricTensor<2, 3>          committed_strain, trial_strain;
  };

  /// Dofs, boundary dof sets, vectors, support points, constraints and matrix of the current
  /// partition.
  void   distribute();
  /// A fresh material point (from the factory) at every quadrature point of the owned cells.
  void   create_materials();
  void   make_constraints(double t, bool homogeneous);
  /// Assembles the residual f_ext - f_int (constrained entries by `constraints_`) and, if asked,
  /// the tangent; updates every material point. Returns ||r|| over free dofs.
  double assemble(double t, bool with_matrix);
  void   solve_linear(dealii::TrilinosWrappers::MPI::Vector &du);
  /// increment_ (ghosted) = u - u_committed, for the owned solution u.
  void   set_increment(const dealii::TrilinosWrappers::MPI::Vector &u);
  /// Largest |component| of grad(u - u_committed) over the Gauss points of all ranks, for the
  /// owned solution u (no material update).
  double largest_gradient_increment(const dealii::TrilinosWrappers::MPI::Vector &u);
  void   commit_step();
  void   rollback_step();
  /// Whether any material point of any rank holds an approximate answer. Collective.
  bool   any_approximate() const;
  void   set_exact(bool exact);
  /// A barrier over communicator_ that sleeps while it waits (ParallelTimes::waiting).
  void   wait_for_all_ranks() const;

  MPI_Comm                                          communicator_;
  BoundaryValueProblem<dim>                         problem_;
  NewtonSettings                                    newton_;
  LoadStepping                                      stepping_;
  LinearSolverSettings                              solver_;
  OutputSettings                                    output_;
  dealii::ConditionalOStream                        pcout_;
  mutable dealii::TimerOutput                       timer_;
  ParallelTimes                                     parallel_times_;
  unsigned int                                      material_threads_ = 1;
  dealii::parallel::distributed::Triangulation<dim> triangulation_;
  dealii::FESystem<dim>                             fe_;
  dealii::DoFHandler<dim>                           dof_handler_;
  const dealii::QGauss<dim>                         quadrature_;
  const dealii::QGauss<dim - 1>                     face_quadrature_;
  dealii::IndexSet                                  owned_dofs_, relevant_dofs_;
  dealii::AffineConstraints<double>                 constraints_;
  dealii::TrilinosWrappers::SparseMatrix            matrix_;
  dealii::TrilinosWrappers::MPI::Vector             rhs_, unconstrained_residual_, internal_force_;
  dealii::TrilinosWrappers::MPI::Vector             solution_owned_, committed_owned_;
  dealii::TrilinosWrappers::MPI::Vector             solution_, increment_; // ghosted
  dealii::CellDataStorage<typename dealii::Triangulation<dim>::cell_iterator, QuadraturePointData> qp_data_;
  std::map<std::pair<boundary_id, unsigned int>, dealii::IndexSet> boundary_dofs_;
  std::vector<std::pair<double, std::string>>       pvd_records_, gauss_pvd_records_;
  std::vector<std::vector<double>>                  residual_history_;
  std::vector<double>                               current_residuals_;
  std::map<dealii::types::global_dof_index, double> activation_offsets_;
  /// Support points of the locally relevant dofs, filled by setup() only if a displacement
  /// condition has a `where` predicate.
  std::map<dealii::types::global_dof_index, Point<dim>> support_points_;
  double                                            force_scale_ = 0.0;
  unsigned int                                      rechecks_ = 0, failed_rechecks_ = 0;
  unsigned int                                      stagnation_accepts_ = 0;
  unsigned int                                      trial_state_failures_ = 0;
  unsigned int                                      limited_iterates_ = 0;
  std::string                                       last_trial_failure_; ///< of the step being solved
  double                                            largest_accepted_residual_ = 0.0;
  unsigned int                                      steps_done_ = 0;
  /// The last committed step's displacement increment and length (LoadStepping::extrapolate);
  /// mutable because writing a checkpoint forgets it (see there). last_dt_ = 0: none.
  mutable dealii::TrilinosWrappers::MPI::Vector     last_increment_;
  mutable double                                    last_dt_ = 0.0;
  /// Weights of the last repartition (of every cell, on every rank), stored in checkpoints so that a restart recreates the same partition; empty:
  /// p4est's default (equal cell counts).
  std::map<std::string, unsigned int>               partition_weights_;
  std::vector<BalanceRecord>                        balance_log_;
  bool                                              is_setup_ = false;
  double                                            time_     = 0.0;
};
} // namespace meniscus::fem
