// A loading program for a periodic cell: a list of stages run in order, with the history
// recorded as CSV. `meniscus rve` builds one from a parameter file; tests and benchmarks build
// them in code.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "dem/control.h"
#include "dem/io.h"
#include "dem/packing.h"

namespace meniscus::dem
{
enum class StageKind
{
  prepare, ///< random gas + isotropic compression to a mean stress or a solid fraction
  relax,   ///< hold the control (no strain rate) until the equilibrium criterion holds
  load,    ///< strain- and/or stress-driven stage until a strain amount on the driving component
  cyclic,  ///< triangular strain cycles of one component: 0 -> +a -> -a -> ... -> 0
  path,    ///< displacement-gradient increments read from a CSV file
  water    ///< change of water content (wetting, drying), then relaxation at the held control
};

struct PrepareSpec
{
  std::size_t   n_grains = 1000;
  SizeSpec      sizes;
  std::uint64_t seed = 1;
  double initial_solid_fraction = 0.3;   ///< of the random gas [-]
  double target_pressure        = 1e3;   ///< mean stress, compression positive [Pa]; 0 = unused
  double target_solid_fraction  = 0.0;   ///< [-]; 0 = unused (then target_pressure is used)
  double friction               = 0.0;   ///< grain friction while compressing [-]
  double pressure_tolerance     = 1e-2;  ///< relative [-]
  double max_strain_per_step    = 1e-4;  ///< cap of the servo [-]
  std::string cell_file;                 ///< load a saved cell instead (exact state)
  std::string sphere_file;               ///< or start from an x y z r list, then compress
};

struct Stage
{
  StageKind   kind = StageKind::relax;
  std::string label;
  Control     control;
  double      local_damping = 0.0;  ///< Cundall damping during the stage [-]
  double      friction      = -1.0; ///< set grain friction from this stage on; < 0 = unchanged
  // load
  double strain_amount = 0.0;       ///< |integral of L_drive dt| at which the stage ends [-]
  // cyclic
  int    cyclic_i = 0, cyclic_j = 1; ///< component of L driven cyclically
  double amplitude = 0.0;            ///< strain amplitude of that component [-]
  double rate      = 0.0;            ///< its rate [1/s] (also the path rate)
  int    cycles    = 0;
  // path
  std::vector<Mat3> increments;      ///< displacement-gradient increments
  // water
  double water_content = 0.0;        ///< w [-]
  // relax / water / prepare
  RelaxCriterion relax;
  PrepareSpec    prepare;
};

struct Program
{
  std::vector<Stage> stages;
  double       time_step_factor = 0.1;
  bool         force_time_step  = false;
  /// A cell read from a 'cell file' keeps the time step it was saved with (so that it continues
  /// bit for bit); false: dt = time_step_factor sqrt(m_min/k_n), as for a prepared packing.
  bool         keep_saved_time_step = true;
  std::int64_t output_interval  = 500;   ///< steps between history rows
  std::int64_t snapshot_interval = 0;    ///< steps between VTU snapshots (0 = none)
  std::string  output_directory;         ///< empty: no files
  bool         progress = true;
  /// tan(phi) of the material's yield locus [-]: > 0, micromechanics() also gives eq. 5's c_th.
  double       macroscopic_friction = 0.0;
};

/// Per-stage figures for the summary.
struct StageReport
{
  std::string  label;
  std::int64_t steps = 0;
  double       wall_s = 0.0;
  bool         converged = true; ///< relaxation criterion met (relax, water, prepare)
  Mat3         stress = Mat3::Zero();
  Mat3         strain = Mat3::Zero();
  std::int64_t n_contacts = 0, n_bridges = 0; ///< at the end of the stage
  /// At the end of the stage no cluster of contacts and bridges spans the periodic cell
  /// (network_spans_cell): the cell carries no macroscopic stress and has no stiffness (a gas,
  /// or a wet cell pulled apart into clumps). Reported, not an error: the caller decides.
  bool         network_lost = false;
};

/// Reads displacement-gradient increments, 9 numbers per row (xx xy xz yx yy yz zx zy zz),
/// comma or blank separated, '#' comments and a non-numeric header line allowed.
std::vector<Mat3> read_increments(const std::string &path);
/// The same from a stream; `name` labels the messages.
std::vector<Mat3> read_increments(std::istream &is, const std::string &name);

class ProgramRunner
{
public:
  ProgramRunner(PeriodicCell &cell, const Program &program);
  /// Runs every stage; returns the reports. Writes history.csv and snapshots if asked.
  std::vector<StageReport> run();
  /// Micromechanical measures of the current state (seed paper eq. 5 and physics notes §4):
  /// n_grains, D_mean_m (number mean), s_polydispersity (<D>^3/<D^3>), solid_fraction,
  /// coordination, liquid_bonds_per_grain_z (bridges at a distance count), kappa_N_per_m (mean
  /// over the bridges of (pi/2) gamma (exp(B) + C)), c_th_over_tan_phi_Pa
  /// = (3/(2 pi)) kappa s phi z / <D>, water_content, and with Program::macroscopic_friction > 0
  /// tan_phi and c_th_Pa = tan_phi * c_th_over_tan_phi_Pa.
  io::Json micromechanics() const;

private:
  void run_stage(const Stage &s, StageReport &r);
  void prepare(const Stage &s, StageReport &r);
  bool relax(const Stage &s, const Control &c, StageReport &r);
  void steps(const Control &c, std::int64_t n, StageReport &r);
  void record();
  void snapshot();

  PeriodicCell  &cell_;
  const Program &program_;
  io::CsvSeries  history_;
  int            stage_index_ = 0;
  double         d_mean_ = 0.0;
  std::int64_t   snapshots_ = 0;
  io::Progress   progress_;
  std::int64_t   planned_steps_ = 0, done_steps_ = 0;
  // Energy budget of a dry loading stage: E_kinetic + E_elastic <= E_0 + W (work V sigma:D dt)
  // up to the integrator's small error. An unstable time step creates energy and is caught.
  bool           check_energy_ = false;
  double         energy_0_ = 0.0, work_ = 0.0;
};

/// Prepares `cell` (its material as set) by a program of one preparation stage: `spec`, Cundall
/// damping `local_damping` during it, equilibrium criterion `relax`; no progress output, no
/// files. The set-up of every benchmark and test that only needs a packing.
void run_preparation(PeriodicCell &cell, const PrepareSpec &spec, double local_damping,
                     const RelaxCriterion &relax = RelaxCriterion{});

/// True when the contacts and bridges form a cluster that wraps around the periodic cell (a
/// closed loop of pairs whose image shifts add up to a non-zero lattice vector): a network that
/// can carry a macroscopic stress. A gas, or a cell pulled apart into separate clumps held by
/// their own bridges, has none.
bool network_spans_cell(const PeriodicCell &cell);

/// The history columns (name [unit]); stresses tension positive, p and q compression positive.
std::vector<std::string> history_columns();
} // namespace meniscus::dem
