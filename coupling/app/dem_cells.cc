#include "coupling/app/dem_cells.h"

#include <deal.II/base/function_parser.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "coupling/app/dem_parameters.h"
#include "coupling/app/output.h"

namespace meniscus::app
{
using dealii::ParameterHandler;
using dealii::Patterns::Anything;
using dealii::Patterns::Double;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;

void declare_dem_cells(ParameterHandler &prm)
{
  prm.enter_subsection("DEM cells");
  declare(prm, "number of packings", "1", Integer(1, 1000),
          "Size of the packing library; each Gauss point takes packing hash(x) mod this, with "
          "seeds 'seed', 'seed'+1, ... of the Packing subsection.");
  declare(prm, "update time step factor", "0", Double(0.0, 0.5),
          "dt = factor * sqrt(m_min / k_n) [-] of the Gauss-point cells once prepared (their "
          "updates, and the wetting or re-pressuring of a point's cell); 0: the Numerics 'time "
          "step factor' of the preparation. The packing library is always prepared with the "
          "latter, so this changes how the updates are integrated, not the sample. At a given "
          "inertial number the strain per step grows with dt: raise 'maximum strain per step' "
          "with it, or that cap sets the steps of an increment.");
  declare(prm, "water content", "0", Anything(),
          "Water content w = m_w/m_s [-] as a function of x, y (and z) [m] and of the pseudo-time "
          "t [-] of the load program, e.g. 0.01, 0.01*(y > 0.05), or 0.01 + 0.02*min(max(t-1, 0), 1) "
          "(wetting from 1 % to 3 % over t in [1, 2]: hold the loads there with the Problem's "
          "'load program'). The cells are wetted at w(x, 0) when they are created; a change "
          "of w in a load step rescales the water of every bridge at the current structure, then "
          "the step's deformation is applied. 0 keeps the cell dry (no capillary code runs).");
  declare(prm, "inertial number", "1e-3", Double(1e-8, 1.0),
          "Inertial number of the imposed cell deformation [-]: sets the strain per DEM step.");
  declare(prm, "maximum strain per step", "1e-5", Double(1e-12, 1e-2),
          "Upper bound of the cell strain increment per DEM step [-].");
  declare(prm, "increment measure", "largest component", Selection("largest component|largest principal strain"),
          "What 'inertial number' and 'maximum strain per step' bound per DEM step: the largest "
          "|component| of the displacement-gradient increment, rotation included (the default), "
          "or its largest principal strain |eigenvalue of sym(H)|, which does not depend on the "
          "frame and leaves out the rigid rotation (the cell's lattice carries it without "
          "dynamics). Equal for stretches along the axes; for a shear of engineering strain g "
          "the first counts g along an axis, 0.75 g at 60 degrees and g/2 at 45, the second "
          "g/2 in any orientation, so at the same inertial number it shears up to twice as fast "
          "(doc/dem.md, Stress and control). 'maximum strain per update' and the Newton trust "
          "region keep the largest component.");
  declare(prm, "minimum steps per update", "20", Integer(1), "DEM steps of an update at least [-].");
  declare(prm, "maximum strain per update", "0.2", Double(1e-6),
          "A Newton iterate that asks a cell for a larger strain increment than this (largest "
          "|component| of the displacement-gradient increment from its committed state) fails "
          "that update before any DEM step, and the load step is cut back [-]. Such an iterate "
          "is the wild prediction of a failing Newton step; running it would cost "
          "1 / 'maximum strain per step' DEM steps per unit strain.");
  declare(prm, "relax unbalanced force tolerance", "0.02", Double(0.0),
          "Relaxation after each increment stops when the unbalanced force ratio is below this [-] ...");
  declare(prm, "relax stress tolerance", "0.01", Double(0.0),
          "... and the stress changes by less than this times max(|p|, 1 Pa) over a window [-].");
  declare(prm, "relax window", "100", Integer(1),
          "DEM steps over which the relaxation's stress change is measured [steps].");
  declare(prm, "relax check interval", "0", Integer(0),
          "DEM steps between two tests of the relaxation criterion [steps]: 0 tests once per "
          "'relax window'; a divisor of the window tests the change over the last whole window "
          "that often (the same criterion, met sooner: 'benchmarks/run.sh relaxation').");
  declare(prm, "maximum relax steps", "2000", Integer(0),
          "Relaxation gives up after this many DEM steps (0: no relaxation).");
  declare(prm, "load balancing cost", "work", Selection("work|wall-time"),
          "What a cell costs when the mesh is repartitioned ('load balancing interval'): work, "
          "the DEM operations of its runs in the last load step, sum of steps * (grains + "
          "interacting pairs), a count, so that a run repartitions the same way every time and "
          "is reproducible bit for bit; wall-time, their measured wall time, which also sees the "
          "machine but differs from run to run (and with it the partitions, the round-off and, "
          "through the cells' chaos past a peak, the results).");
  declare(prm, "cell replications", "3", Integer(0, 10),
          "A cell flattened below its interaction cut-off (lattice height < largest diameter + "
          "bridge range + skin: the local strain of a shear band) is doubled along that lattice "
          "vector, at most this many times (up to 2^n times the packing's grains) [-]. The "
          "doubled cell is the same periodic packing, so the answer is unchanged and only the "
          "cost grows; the field 'grains' shows which points replicated. 0: such a cell fails "
          "its update (the load step is cut back).");
  declare(prm, "relax local damping", "0.2", Double(0.0, 0.99),
          "Cundall non-viscous damping alpha during the relaxation after each increment [-]; the "
          "increment itself always runs undamped (the Packing subsection's 'local damping' "
          "applies to the preparation only).");
  declare(prm, "increment local damping", "0", Double(0.0, 0.99),
          "Cundall damping alpha during the increment itself [-]. 0 (default): loading runs "
          "undamped. Not a material law (it is not a smooth function of the velocities, so it "
          "makes the cell's answer rough at small strains); a robustness knob to measure.");
  declare(prm, "mass scaling", "false", dealii::Patterns::Bool(),
          "During each update give every grain the mass of the heaviest (restored exactly "
          "afterwards): the time step, set by the lightest grain, grows by sqrt(m_max / m_min), "
          "and 'maximum strain per step' with it; the inertial number is taken with the scaled "
          "mean density. Quasi-static answers only (the equilibrium does not depend on the "
          "masses); measured by 'benchmarks/run.sh relaxation'.");
  declare(prm, "tangent", "scaled-network", Selection("network|scaled-network|secant|perturbation"),
          "network: contact-network stiffness (springs, bridges' df/dgap, sliding contacts "
          "without tangential stiffness), the affine unrelaxed response; scaled-network: the "
          "same times the secant ratio measured along the increment (clamped to [0.02, 1]), "
          "which follows relaxation and sliding; secant: the network stiffness corrected by rank "
          "one so that it reproduces the stress change of the increment just run (Broyden), "
          "the other directions unchanged, its stiffness along the increment kept within "
          "[0.02, 1] of the network's; perturbation: finite differences of 6 extra cell runs.");
  declare(prm, "reuse unchanged increment", "true", dealii::Patterns::Bool(),
          "Exact shortcut: an update whose displacement-gradient increment is bit for bit the one "
          "of the answer the point holds returns that answer without running the cell (the DEM is "
          "deterministic); the committed state is the answer to a zero increment, so the first "
          "assembly of each load step, at the committed configuration, runs no DEM. false: every "
          "update runs the cell (a zero increment then runs 'minimum steps per update' and a "
          "relaxation).");
  declare(prm, "tangent answer tolerance", "0", Double(0.0, 1e-2),
          "Approximation, off at 0: an update whose increment differs from that of the point's "
          "last DEM answer in this load step by at most this strain (largest component of the "
          "symmetric difference) [-] answers from that answer's stress and tangent without running "
          "the cell. A converged step with any such answer is re-assembled with DEM updates only "
          "and commits only if still converged, so committed states are always DEM states. "
          "summary.json counts DEM runs, reused and tangent answers; the VTU fields dem_runs, "
          "reused_answers and tangent_answers show which Gauss points ran the DEM.");
  declare(prm, "skip strain tolerance", "0", Double(0.0, 1e-2),
          "Step skipping, an approximation, off at 0: a Gauss point answers a whole load step from "
          "the stress and tangent of its last DEM state, without running the cell, while the strain "
          "e accumulated since that state (largest component of its symmetric part) is at most this "
          "[-], the estimated error r e is at most 'skip error tolerance', fewer than 'maximum "
          "skipped steps' steps in a row were skipped, and the point has not run the DEM earlier "
          "in the same load step (answers that switch between tangent and DEM from one Newton "
          "iteration to the next stall Newton). The skipped strain is not lost: the next DEM "
          "run drives the cell through all of it. Error indicator of a DEM answer: |sigma_DEM - "
          "(sigma_d + C_d : eps)| / max(|sigma_DEM|, 1 Pa) (Frobenius norms), how far the tangent "
          "missed the step just run; r is that miss per unit strain of the step. A forced "
          "re-check (a step skipped but for the count) measures the error one more skipped "
          "answer would have had (summary.json: skip_forced_recheck_error_*). VTU fields skipped_steps and "
          "tangent_error_indicator show which points ran the DEM.");
  declare(prm, "skip error tolerance", "0.01", Double(0.0),
          "Largest estimated relative stress error r e [-] of a skipped step (see 'skip strain "
          "tolerance').");
  declare(prm, "maximum skipped steps", "4", Integer(1),
          "Consecutive load steps a point may skip before a forced DEM re-check [-].");
  declare(prm, "surrogate yield ratio", "0", Double(0.0, 1.0),
          "Cohesive-frictional surrogate, an approximation, off at 0: a Gauss point answers a whole "
          "load step from linear elasticity about its last DEM state (stress and tangent of that "
          "state, as step skipping does) while the mobilised Mohr-Coulomb strength f = (s1 - s3) / "
          "((s1 + s3) sin phi + 2 c cos phi) (principal stresses, compression positive) of both "
          "that state and the surrogate's answer is at most this ratio [-], 0 < ratio < 1, and the "
          "estimated error r e is at most 'skip error tolerance' (the surrogate lifts the strain "
          "limit 'skip strain tolerance' far from failure, not the error estimate), with "
          "c = 'surrogate cohesion' and phi = 'surrogate friction angle' calibrated from cell tests "
          "of the same cells. Same rules as 'skip strain tolerance' (not before the point's first "
          "DEM answer, not after a DEM run in the step, at most 'maximum skipped steps' in a row, never in a wetting or drying step); "
          "approaching failure switches the point to the DEM. VTU fields mobilised_strength and "
          "ran_dem show which points ran the DEM; summary.json counts surrogate_answers.");
  declare(prm, "surrogate cohesion", "0", Double(0.0),
          "Cohesion c of the surrogate's Mohr-Coulomb surface [Pa] (see 'surrogate yield ratio').");
  declare(prm, "surrogate friction angle", "30", Double(0.0, 89.0),
          "Friction angle phi of the surrogate's Mohr-Coulomb surface [degrees] (see 'surrogate "
          "yield ratio').");
  declare(prm, "minimum coordination", "1", Double(0.0),
          "Below this many contacts per grain the cell has lost its network: the fallback tangent "
          "is used and the point is flagged (field fallback_tangent) [-].");
  declare(prm, "fallback modulus", "1e4", Double(1e-300),
          "Young's modulus of the isotropic fallback tangent [Pa] (Poisson's ratio 0.2). The fallback "
          "also replaces, flagged the same way, any tangent that is not finite or is singular (smallest "
          "singular value below 1e-6 of its largest: e.g. probes that changed nothing), whatever "
          "'tangent' is; it then takes 1e-3 of the rejected operator's largest singular value when that "
          "is larger.");
  declare_dem_material(prm);
  declare_dem_numerics(prm);
  declare_packing(prm);
  prm.leave_subsection();
}

namespace
{
std::string coordinates(const dealii::Point<3> &x)
{
  std::ostringstream os;
  os << x[0] << ", " << x[1] << ", " << x[2];
  return os.str();
}

bool depends_on_time(const DemCells &cells)
{
  // muParser has no dependency query: compare the values at a few times and places.
  const dealii::Point<3> places[] = {{0, 0, 0}, {0.3, 0.7, 0.1}, {1.3, -0.4, 2.1}};
  for (const auto &x : places)
    for (const double t : {0.37, 1.0, 1.73, 2.9, 7.1})
      if (cells.water_content(x, t) != cells.water_content(x, 0.0))
        return true;
  for (const double t : cells.check_times)
    if (cells.water_content(places[0], t) != cells.water_content(places[0], 0.0))
      return true;
  return false;
}
} // namespace

std::shared_ptr<DemCells> parse_dem_cells(ParameterHandler &prm)
{
  auto cells = std::make_shared<DemCells>();
  auto settings = std::make_shared<coupling::DemPointSettings>();
  prm.enter_subsection("DEM cells");
  const int n_packings = prm.get_integer("number of packings");
  const double update_dt_factor = prm.get_double("update time step factor");
  cells->water_expression = prm.get("water content");
  auto &h = settings->homogenization;
  h.inertial_number     = prm.get_double("inertial number");
  h.max_strain_per_step = prm.get_double("maximum strain per step");
  h.increment_measure   = dem::increment_measure_from_name(prm.get("increment measure"),
                                                            "subsection 'DEM cells': increment measure");
  h.min_steps           = prm.get_integer("minimum steps per update");
  h.max_increment_strain = prm.get_double("maximum strain per update");
  h.relax.ufr_tolerance    = prm.get_double("relax unbalanced force tolerance");
  h.relax.stress_tolerance = prm.get_double("relax stress tolerance");
  h.relax.window           = prm.get_integer("relax window");
  h.relax.check_interval   = prm.get_integer("relax check interval");
  h.relax.max_steps        = prm.get_integer("maximum relax steps");
  dem::check_relax_criterion(h.relax);
  h.relax_local_damping    = prm.get_double("relax local damping");
  h.increment_local_damping = prm.get_double("increment local damping");
  h.mass_scaling           = prm.get_bool("mass scaling");
  h.min_coordination       = prm.get_double("minimum coordination");
  h.fallback_modulus       = prm.get_double("fallback modulus");
  settings->reuse_unchanged_increment = prm.get_bool("reuse unchanged increment");
  settings->tangent_answer_tolerance  = prm.get_double("tangent answer tolerance");
  settings->skip_strain_tolerance     = prm.get_double("skip strain tolerance");
  settings->skip_error_tolerance      = prm.get_double("skip error tolerance");
  settings->max_skipped_steps         = prm.get_integer("maximum skipped steps");
  settings->surrogate_yield_ratio     = prm.get_double("surrogate yield ratio");
  if (settings->surrogate_yield_ratio >= 1.0)
    throw dem::InputError("subsection 'DEM cells': surrogate yield ratio = " + prm.get("surrogate yield ratio") +
                          "; allowed: 0 (off) or 0 < ratio < 1 (at 1 the surrogate would answer on "
                          "the yield surface itself)");
  settings->surrogate_cohesion       = prm.get_double("surrogate cohesion");
  settings->surrogate_friction_angle = prm.get_double("surrogate friction angle") * M_PI / 180.0;
  settings->balance_by_wall_time      = prm.get("load balancing cost") == "wall-time";
  const std::string tangent = prm.get("tangent");
  settings->tangent = tangent == "network"          ? coupling::TangentKind::network
                    : tangent == "scaled-network"   ? coupling::TangentKind::scaled_network
                    : tangent == "secant"           ? coupling::TangentKind::secant
                                                    : coupling::TangentKind::perturbation;
  dem::PeriodicCell prototype;
  prototype.material = parse_dem_material(prm);
  prototype.water.rule = parse_water_rule(prm);
  dem::Program program;
  parse_dem_numerics(prm, prototype, program);
  program.progress = false;
  const dem::Stage prepare = parse_packing(prm);
  const int replications = prm.get_integer("cell replications");
  prm.leave_subsection();
  // Validate the expression now: a typo must be refused before any cell is prepared.
  cells->water = std::make_shared<dealii::FunctionParser<3>>(1);
  try
    {
      cells->water->initialize("x,y,z,t", cells->water_expression, {}, true);
      (void)cells->water_content(dealii::Point<3>(), 0.0);
    }
  catch (...)
    {
      throw dem::InputError("subsection 'DEM cells': water content = '" + cells->water_expression +
                            "' is not a function of x, y, z, t that can be evaluated");
    }
  cells->water_follows_time   = depends_on_time(*cells);
  cells->preparation_pressure = prepare.prepare.target_pressure;
  for (int k = 0; k < n_packings; ++k)
    {
      dem::PeriodicCell c = prototype;
      dem::Program p = program;
      dem::Stage s = prepare;
      s.prepare.seed += k;
      p.stages = {s};
      dem::ProgramRunner(c, p).run();
      c.L.setZero();
      c.compute_stiffness = false; // strain-driven from now on: no servo
      if (update_dt_factor > 0.0)
        c.set_time_step_factor(update_dt_factor, program.force_time_step);
      cells->library.push_back(std::move(c));
    }
  // Relative to the cells as prepared: a packing read from a cell file or a sphere list has
  // its own grain count, not 'number of grains'.
  std::size_t largest_packing = 0;
  for (const auto &c : cells->library)
    largest_packing = std::max(largest_packing, c.grains.size());
  h.max_grains = replications > 0 ? largest_packing << replications : 0;
  // The factory sets the water content (a water stage) or makes it a relaxation, and the
  // isotropic target pressure of each point.
  dem::Stage &initial = cells->initial_stage;
  initial.kind  = dem::StageKind::water;
  initial.relax = prepare.relax;
  initial.local_damping = prepare.local_damping;
  for (int a = 0; a < 3; ++a)
    {
      initial.control.stress_driven[a] = true;
      initial.control.target_stress[a] = -cells->preparation_pressure;
    }
  cells->settings = settings;
  return cells;
}

double DemCells::bulk_density() const
{
  double sum = 0.0;
  for (const auto &c : library)
    sum += c.material.density * c.solid_fraction();
  return sum / library.size();
}

double DemCells::water_content(const dealii::Point<3> &x, double t) const
{
  water->set_time(t);
  return water->value(x);
}

void DemCells::set_check_times(std::vector<double> times)
{
  check_times        = std::move(times);
  water_follows_time = depends_on_time(*this);
}

template <int dim>
std::function<std::unique_ptr<fem::MaterialPoint>(const dealii::Point<dim> &)>
dem_material_factory(std::shared_ptr<DemCells> cells)
{
  return [cells](const dealii::Point<dim> &x) -> std::unique_ptr<fem::MaterialPoint> {
    dealii::Point<3> x3;
    for (unsigned int d = 0; d < dim; ++d)
      x3[d] = x[d];
    // Position hash on a 1 um grid: reproducible on any number of ranks.
    std::uint64_t key = 1469598103934665603ull;
    for (unsigned int d = 0; d < dim; ++d)
      {
        key ^= static_cast<std::uint64_t>(std::llround(x[d] * 1e6));
        key *= 1099511628211ull;
      }
    const std::size_t index = key % cells->library.size();
    std::vector<double> times = cells->check_times;
    times.push_back(0.0);
    for (const double t : times)
      if (const double v = cells->water_content(x3, t); !(v >= 0.0 && v <= 1.0))
        throw dem::InputError("subsection 'DEM cells': water content = '" + cells->water_expression +
                              "' evaluates to " + std::to_string(v) + " at a Gauss point at t = " +
                              std::to_string(t) + "; allowed: 0 <= w <= 1");
    const double w = cells->water_content(x3, 0.0);
    const double p = cells->initial_pressure ? cells->initial_pressure(x3) : cells->preparation_pressure;
    if (!(p > 0.0) || !std::isfinite(p))
      throw dem::InputError("a DEM cell at (" + coordinates(x3) + ") m would start at a mean pressure of " +
                            std::to_string(p) + " Pa; allowed: > 0 (a cell needs confinement)");
    std::function<double(double)> water_at;
    if (cells->water_follows_time)
      water_at = [cells, x3](double t) { return cells->water_content(x3, t); };
    if (w == 0.0 && p == cells->preparation_pressure)
      return std::make_unique<coupling::DemMaterialPoint>(cells->settings, cells->library[index], water_at);
    // Cells are created serially on each rank, so a plain cache is enough.
    const auto state = std::make_tuple(index, w, p);
    auto it = cells->initial_states.find(state);
    if (it == cells->initial_states.end())
      {
        dem::PeriodicCell c = cells->library[index];
        c.compute_stiffness = true;
        dem::Program program;
        program.progress = false;
        dem::Stage s = cells->initial_stage;
        if (w > 0.0)
          s.water_content = w;
        else
          s.kind = dem::StageKind::relax;
        for (int a = 0; a < 3; ++a)
          s.control.target_stress[a] = -p;
        program.stages = {s};
        if (!dem::ProgramRunner(c, program).run().back().converged)
          throw dem::RunError("the DEM cell of the Gauss point at (" + coordinates(x3) + ") m did not settle at " +
                              std::to_string(p) + " Pa (water content " + std::to_string(w) + ") within " +
                              std::to_string(s.relax.max_steps) + " relaxation steps (Packing subsection)");
        c.L.setZero();
        c.compute_stiffness = false;
        it = cells->initial_states.emplace(state, std::move(c)).first;
      }
    return std::make_unique<coupling::DemMaterialPoint>(cells->settings, it->second, water_at);
  };
}

template std::function<std::unique_ptr<fem::MaterialPoint>(const dealii::Point<2> &)>
dem_material_factory<2>(std::shared_ptr<DemCells>);
template std::function<std::unique_ptr<fem::MaterialPoint>(const dealii::Point<3> &)>
dem_material_factory<3>(std::shared_ptr<DemCells>);
} // namespace meniscus::app
