// `meniscus bvp FILE.prm`: a quasi-static boundary-value problem (biaxial, strip footing, vertical
// cut, triaxial) solved by the finite-element side with a chosen material.
#include <deal.II/base/mpi.h>
#include <deal.II/base/parameter_handler.h>

#include <array>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <algorithm>
#include <functional>
#include <filesystem>
#include <numeric>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>

#include <sched.h>

#include "coupling/app/command.h"
#include "coupling/app/dem_cells.h"
#include "coupling/dem_material_point.h"
#include "coupling/app/output.h"
#include "dem/types.h"
#include "fem/boundary_problems.h"
#include "fem/materials.h"

namespace meniscus::app
{
namespace
{
using dealii::ParameterHandler;
using dealii::Patterns::Anything;
using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::FileName;
using dealii::Patterns::Integer;
using dealii::Patterns::List;
using dealii::Patterns::Selection;

constexpr double degree = M_PI / 180;

struct ProblemParameters
{
  std::string  type;
  unsigned int fe_degree = 2, quadrature_points = 0;
  std::string  mesh_file;
  double       gravity = 9.81;
  std::string  load_program;

  static void declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Problem");
    app::declare(prm, "load program", "", Anything(),
                 "Piecewise-linear load time s(t) as pseudo-time:load-time pairs [-], e.g. "
                 "'0:0, 1:1, 2:1, 3:2': the loads of the problem's own program (footing pushed for "
                 "s in [1, 2], gravity factor s of a vertical cut, axial strain of a DEM biaxial "
                 "over s in [0, 2]) are evaluated at s(t), so a stage where s stays constant holds "
                 "the boundary loads (a wetting or drying stage, with a water content that is a "
                 "function of t) and one where s decreases unloads. Starts at 0:0, t strictly "
                 "increasing, 0 <= s <= the end of the problem's own program; the run ends at the "
                 "last t. Empty: s = t.");
    app::declare(prm, "type", "biaxial", Selection("biaxial|footing|vertical-cut|triaxial"),
                 "biaxial: plane-strain compression between smooth platens (subsection Compression "
                 "test); footing: rigid strip footing on a layer (Footing); vertical-cut: gravity "
                 "increased to collapse (Vertical cut); triaxial: 3D compression (Compression test).");
    app::declare(prm, "finite element degree", "2", Integer(1, 2),
                 "Polynomial degree of the FE_Q displacement element [-].");
    app::declare(prm, "quadrature points", "0", Integer(0, 5),
                 "Gauss points per direction [-]; 0: degree + 1 (full). degree (reduced) relieves "
                 "volumetric locking in incompressible plastic flow (2x2 for Q2 is advised for limit "
                 "loads).");
    app::declare(prm, "mesh file", "", FileName(),
                 "Gmsh .msh file replacing the generated mesh (empty: generate). Physical tags must "
                 "be the boundary ids: 0 x-min, 1 x-max, 2 bottom, 3 top, 4 y-min (3D), 5 y-max "
                 "(3D), 6 footing.");
    app::declare(prm, "gravity", "9.81", Double(0.0, 100.0),
                 "Gravitational acceleration g [m/s^2] (footing and vertical cut).");
    prm.leave_subsection();
  }
  void parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Problem");
    type              = prm.get("type");
    fe_degree         = prm.get_integer("finite element degree");
    quadrature_points = prm.get_integer("quadrature points");
    mesh_file         = prm.get("mesh file");
    gravity           = prm.get_double("gravity");
    load_program      = prm.get("load program");
    prm.leave_subsection();
    if (!mesh_file.empty() && !std::filesystem::is_regular_file(mesh_file))
      throw dem::InputError("subsection 'Problem': mesh file = '" + mesh_file + "' does not exist");
  }
};

struct CompressionParameters : fem::CompressionTestParameters
{
  static void declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Compression test");
    app::declare(prm, "width", "0.05", Double(1e-6), "Full specimen width B [m] (square section in 3D).");
    app::declare(prm, "height", "0.1", Double(1e-6), "Specimen height H [m].");
    app::declare(prm, "specimen", "half", Selection("half|full"),
                 "half: half (2D) or quarter (3D) of the specimen with symmetry planes at x = 0 "
                 "(and y = 0); full: the whole section [0, B], pressure on every lateral face, the "
                 "bottom nodes on the centre line x = B/2 (and y = B/2) held horizontally so that "
                 "the smooth platens stay smooth and non-symmetric modes (shear bands) are free. "
                 "full needs a mesh node on the centre line (Q1: even 'cells across').");
    app::declare(prm, "cells across", "4", Integer(1, 1000),
                 "Cells over B/2 (half) or over B (full) before refinement [-].");
    app::declare(prm, "cells high", "8", Integer(1, 1000), "Cells over H before refinement [-].");
    app::declare(prm, "refinements", "1", Integer(0, 8), "Global refinements [-].");
    app::declare(prm, "confining pressure", "1e5", Double(0.0),
                 "Lateral pressure [Pa], compression positive, ramped in during t in [0, 1].");
    app::declare(prm, "final axial strain", "0.05", Double(0.0, 0.5),
                 "Platen displacement over H reached at t = 2 [-], compression positive.");
    prm.leave_subsection();
  }
  void parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Compression test");
    width              = prm.get_double("width");
    height             = prm.get_double("height");
    cells_across       = prm.get_integer("cells across");
    full_specimen      = prm.get("specimen") == "full";
    cells_high         = prm.get_integer("cells high");
    refinements        = prm.get_integer("refinements");
    confining_pressure = prm.get_double("confining pressure");
    final_axial_strain = prm.get_double("final axial strain");
    prm.leave_subsection();
  }
};

struct FootingSection : fem::FootingParameters
{
  static void declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Footing");
    app::declare(prm, "footing width", "2", Double(1e-6), "Full footing width B [m].");
    app::declare(prm, "domain half width", "10", Double(1e-6),
                 "Distance from the symmetry plane to the far lateral boundary [m]; > B/2.");
    app::declare(prm, "depth", "10", Double(1e-6), "Layer depth above the rough rigid base [m].");
    app::declare(prm, "cells under footing", "4", Integer(1, 1000), "Cells over B/2 before refinement [-].");
    app::declare(prm, "grading", "1.25", Double(1.0, 3.0), "Cell size growth ratio away from the footing [-].");
    app::declare(prm, "refinements", "0", Integer(0, 8), "Global refinements [-].");
    app::declare(prm, "final settlement", "0.1", Double(0.0), "Footing settlement reached at t = 2 [m].");
    app::declare(prm, "rough", "false", Bool(), "Rough footing (horizontal displacement held) instead of smooth.");
    prm.leave_subsection();
  }
  void parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Footing");
    footing_width       = prm.get_double("footing width");
    domain_half_width   = prm.get_double("domain half width");
    depth               = prm.get_double("depth");
    cells_under_footing = prm.get_integer("cells under footing");
    grading             = prm.get_double("grading");
    refinements         = prm.get_integer("refinements");
    final_settlement    = prm.get_double("final settlement");
    rough               = prm.get_bool("rough");
    prm.leave_subsection();
    if (!(domain_half_width > footing_width / 2))
      throw dem::InputError("subsection 'Footing': domain half width = " + std::to_string(domain_half_width) +
                            " m must exceed footing width / 2 = " + std::to_string(footing_width / 2) + " m");
  }
};

struct CutSection : fem::VerticalCutParameters
{
  static void declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Vertical cut");
    app::declare(prm, "height", "10", Double(1e-6), "Cut height H [m].");
    app::declare(prm, "length", "20", Double(1e-6), "Soil behind the face [m].");
    app::declare(prm, "cells high", "8", Integer(1, 1000), "Cells over H before refinement [-].");
    app::declare(prm, "cells long", "16", Integer(1, 1000), "Cells over the length before refinement [-].");
    app::declare(prm, "refinements", "1", Integer(0, 8), "Global refinements [-].");
    app::declare(prm, "maximum gravity factor", "3", Double(1e-3, 1e3),
                 "Gravity multiplier at the end of the program [-]; t = 1 is the real weight, the "
                 "run stops at collapse if that comes first. material = dem: the program starts "
                 "with an excavation (below) and this is the end of s > 1.");
    app::declare(prm, "surcharge", "0", Double(0.0),
                 "Pressure q on the top surface [Pa], applied from t = 0. material = dem: > 0 "
                 "(the shallowest cells need confinement). The cells start in a geostatic "
                 "isotropic state p(y) = q + rho_b g (H - y) (rho_b: the cells' bulk density, "
                 "earth pressure coefficient 1), held on the face x = 0 by the excavated soil's "
                 "support p(y); over s in [0, 1] that support is removed (excavation at the real "
                 "weight), then for s > 1 gravity is multiplied by s.");
    app::declare(prm, "reference cohesion", "-1", Double(),
                 "Cohesion c of the soil [Pa] for the Rankine estimates in summary.json (material "
                 "= dem: from the cells' own element tests); < 0: none (drucker-prager uses its own c "
                 "and phi).");
    app::declare(prm, "reference friction angle", "30", Double(0.0, 89.0),
                 "Friction angle phi of the soil [deg] for the Rankine estimates (with 'reference "
                 "cohesion').");
    prm.leave_subsection();
  }
  void parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Vertical cut");
    height         = prm.get_double("height");
    length         = prm.get_double("length");
    cells_high     = prm.get_integer("cells high");
    cells_long     = prm.get_integer("cells long");
    refinements    = prm.get_integer("refinements");
    maximum_factor = prm.get_double("maximum gravity factor");
    surcharge      = prm.get_double("surcharge");
    reference_cohesion       = prm.get_double("reference cohesion");
    reference_friction_angle = prm.get_double("reference friction angle") * degree;
    prm.leave_subsection();
  }
  double reference_cohesion = -1, reference_friction_angle = 0; ///< [Pa], [rad]
};

struct MaterialParameters
{
  std::string                  name;
  double                       density = 0;
  fem::DruckerPragerParameters dp;
  std::vector<double>          weak_center;
  double                       weak_radius = 0, weak_factor = 1;
  std::shared_ptr<DemCells>    dem_cells; ///< material = dem: packing library and cell settings

  static void declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    app::declare(prm, "material", "drucker-prager", Selection("linear-elastic|drucker-prager|dem"),
                 "Constitutive law at every quadrature point; dem: a periodic DEM cell per point, "
                 "set up in subsection 'DEM cells'.");
    app::declare(prm, "density", "2000", Double(0.0),
                 "Mass density rho [kg/m^3] (body force rho g; footing and vertical cut). material = "
                 "dem: 0 there, it is not an input (a DEM soil weighs its cells' own bulk density; "
                 "Problem/gravity = 0 makes a footing layer weightless).");
    app::declare(prm, "Young's modulus", "2e7", Double(1.0), "E [Pa].");
    app::declare(prm, "Poisson's ratio", "0.3", Double(-0.999, 0.499), "nu [-].");
    app::declare(prm, "cohesion", "1e4", Double(0.0), "Initial cohesion c0 [Pa] (drucker-prager).");
    app::declare(prm, "friction angle", "30", Double(0.0, 89.0), "phi [deg] (drucker-prager).");
    app::declare(prm, "dilatancy angle", "0", Double(0.0, 89.0),
                 "psi [deg] <= friction angle; psi = phi is associated flow (drucker-prager).");
    app::declare(prm, "hardening modulus", "0", Double(),
                 "H = dc/d(eps_p_bar) [Pa]; negative softens down to 'residual cohesion'.");
    app::declare(prm, "residual cohesion", "0", Double(0.0), "Lower bound of the cohesion under softening [Pa].");
    app::declare(prm, "cone matching", "plane-strain", Selection("plane-strain|outer|inner"),
                 "Drucker-Prager cone fitted to Mohr-Coulomb: plane-strain (same plane-strain "
                 "collapse load; with phi = 0 sqrt(J2) <= c, Tresca at collapse), outer "
                 "(compression corners), inner (extension corners).");
    app::declare(prm, "weak zone center", "0,0,0", List(Double(), 3, 3),
                 "Centre of a disc (2D) or ball (3D) of reduced cohesion, x,y,z [m] (z ignored in 2D).");
    app::declare(prm, "weak zone radius", "0", Double(0.0), "Radius of the weak zone [m]; 0: none.");
    app::declare(prm, "weak zone cohesion factor", "0.5", Double(0.0, 1.0),
                 "Cohesion multiplier inside the weak zone [-] (triggers a shear band).");
    prm.leave_subsection();
    declare_dem_cells(prm);
  }
  void parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    name                 = prm.get("material");
    density              = prm.get_double("density");
    dp.youngs_modulus    = prm.get_double("Young's modulus");
    dp.poissons_ratio    = prm.get_double("Poisson's ratio");
    dp.cohesion          = prm.get_double("cohesion");
    dp.friction_angle    = prm.get_double("friction angle") * degree;
    dp.dilatancy_angle   = prm.get_double("dilatancy angle") * degree;
    dp.hardening_modulus = prm.get_double("hardening modulus");
    dp.residual_cohesion = prm.get_double("residual cohesion");
    const std::string m  = prm.get("cone matching");
    dp.matching = m == "outer" ? fem::ConeMatching::outer : m == "inner" ? fem::ConeMatching::inner
                                                                         : fem::ConeMatching::plane_strain;
    weak_center = dealii::Utilities::string_to_double(dealii::Utilities::split_string_list(prm.get("weak zone center")));
    weak_radius = prm.get_double("weak zone radius");
    weak_factor = prm.get_double("weak zone cohesion factor");
    prm.leave_subsection();
    if (name == "dem")
      dem_cells = parse_dem_cells(prm);
    if (dp.dilatancy_angle > dp.friction_angle)
      throw dem::InputError("subsection 'Material': dilatancy angle = " + prm_value(dp.dilatancy_angle / degree) +
                            " deg exceeds friction angle = " + prm_value(dp.friction_angle / degree) +
                            " deg; allowed: 0 <= dilatancy angle <= friction angle");
    if (name == "drucker-prager" && dp.friction_angle == 0 && dp.cohesion == 0)
      throw dem::InputError("subsection 'Material': cohesion = 0 with friction angle = 0 leaves no strength; "
                            "give a cohesion > 0 Pa or a friction angle > 0 deg");
  }
  static std::string prm_value(double v)
  {
    std::ostringstream os;
    os << v;
    return os.str();
  }
};

/// The one place where the material of every quadrature point is chosen. A DEM material point
/// plugs in here as another branch returning a factory (it may ignore the position or use it to
/// seed its packing).
/// A DEM soil weighs its cells' own bulk density rho_b (grain density times solid fraction), so
/// the Material 'density' is not an input and must be 0. Its cells start in the geostatic state
/// of level ground under a surcharge q, p(y) = q + rho_b g (top - y), with an earth-pressure
/// coefficient of 1 (the cells' isotropic preparation); with g = 0 that is p = q everywhere.
/// Returns rho_b; the body force, held or multiplied, is the problem's.
double start_dem_soil_geostatic(const MaterialParameters &m, const std::string &type, double q, double g, double top)
{
  const double rho_b = m.dem_cells->bulk_density();
  if (m.density > 0.0)
    throw dem::InputError("subsection 'Material': density = " + MaterialParameters::prm_value(m.density) +
                          " kg/m^3 with material = dem and type = " + type + "; allowed: 0 (a DEM soil weighs "
                          "its cells' own bulk density, here " + MaterialParameters::prm_value(rho_b) +
                          " kg/m^3; subsection 'Problem': gravity = 0 for a weightless soil)");
  m.dem_cells->initial_pressure = [=](const dealii::Point<3> &x) { return q + rho_b * g * (top - x[1]); };
  return rho_b;
}

template <int dim>
fem::MaterialFactory<dim> material_factory(const MaterialParameters &m)
{
  if (m.name == "dem")
    return dem_material_factory<dim>(m.dem_cells);
  if (m.name == "linear-elastic")
    {
      const double E = m.dp.youngs_modulus, nu = m.dp.poissons_ratio;
      return [E, nu](const dealii::Point<dim> &) { return std::make_unique<fem::LinearElasticMaterial>(E, nu); };
    }
  const fem::DruckerPragerMaterial prototype(m.dp); // validates once, before the mesh exists
  fem::DruckerPragerParameters     weak = m.dp;
  weak.cohesion *= m.weak_factor;
  weak.residual_cohesion = std::min(weak.residual_cohesion, weak.cohesion);
  const fem::DruckerPragerMaterial weak_prototype(weak);
  dealii::Point<dim>               center;
  for (unsigned int d = 0; d < dim; ++d)
    center[d] = m.weak_center[d];
  const double radius = m.weak_radius;
  return [=](const dealii::Point<dim> &x) -> std::unique_ptr<fem::MaterialPoint> {
    if (radius > 0 && x.distance(center) < radius)
      return weak_prototype.clone();
    return prototype.clone();
  };
}

struct SolverSection
{
  fem::NewtonSettings       newton;
  fem::LoadStepping         stepping;
  fem::LinearSolverSettings linear;
  fem::OutputSettings       output;
  std::vector<std::vector<double>> snapshot_points; ///< as written; checked against dim later [m]
  int                       history_digits = 10; ///< significant digits in history.csv

  /// 'x, y; x, y' into points; a bad number names the entry and the value.
  static std::vector<std::vector<double>> parse_points(const std::string &text, const std::string &entry)
  {
    std::vector<std::vector<double>> points;
    for (const auto &item : dealii::Utilities::split_string_list(text, ';'))
      {
        std::vector<double> x;
        for (const auto &c : dealii::Utilities::split_string_list(item, ','))
          {
            std::size_t used = 0;
            double      v    = 0.0;
            try
              {
                v = std::stod(c, &used);
              }
            catch (const std::exception &)
              {
                used = 0;
              }
            if (used != c.size() || !std::isfinite(v))
              throw dem::InputError("subsection 'Output': " + entry + " = '" + text + "': '" + c +
                                    "' is not a finite number; allowed: points written 'x, y; x, y' [m]");
            x.push_back(v);
          }
        points.push_back(std::move(x));
      }
    return points;
  }


  /// The snapshot points as the problem's points, checked against its dimension and material
  /// (before any DEM cell is prepared: a refusal is immediate).
  void set_snapshot_points(unsigned int dim, const std::string &material)
  {
    for (const auto &x : snapshot_points)
      {
        if (x.size() != dim)
          throw dem::InputError("subsection 'Output': snapshot points: a point with " + std::to_string(x.size()) +
                                " coordinates in a " + std::to_string(dim) + "D problem; allowed: " +
                                std::to_string(dim) + " per point");
        std::array<double, 3> p{{0.0, 0.0, 0.0}};
        std::copy(x.begin(), x.end(), p.begin());
        output.snapshot_points.push_back(p);
      }
    if (!output.snapshot_points.empty() && material != "dem")
      throw dem::InputError("subsection 'Output': snapshot points are given with material = " + material +
                            "; allowed: only with material = dem (a closed-form law has no internal state "
                            "to show)");
    if (!output.snapshot_points.empty() && !output.write_vtu)
      throw dem::InputError("subsection 'Output': snapshot points are given with write vtu = false; allowed: "
                            "write vtu = true (snapshots are VTU files)");
  }

  static void declare(ParameterHandler &prm)
  {
    prm.enter_subsection("Newton");
    app::declare(prm, "maximum iterations", "20", Integer(1, 1000), "Newton iterations per step before a cut-back [-].");
    app::declare(prm, "relative tolerance", "1e-8", Double(0.0, 1.0),
                 "Converged when ||r|| <= max(absolute, relative * ||f_int||), r the residual force "
                 "on free dofs, f_int the internal force on all dofs [-].");
    app::declare(prm, "absolute tolerance", "1e-9", Double(0.0),
                 "Absolute residual force tolerance [N] (N/m in plane strain).");
    app::declare(prm, "tangent", "consistent", Selection("consistent|step-initial"),
                 "consistent: full Newton with the algorithmic tangent of every update; "
                 "step-initial: modified Newton keeping the tangent of the first iteration of a step.");
    app::declare(prm, "line search", "true", Bool(), "Backtracking (Armijo) on ||r|| when an iteration fails to reduce it.");
    app::declare(prm, "line search steps", "6", Integer(0, 50), "Largest number of halvings [-].");
    app::declare(prm, "maximum iterate strain", "0", Double(0.0),
                 "Trust region, off at 0: a Newton update that would ask some Gauss point for a strain "
                 "(largest component of the displacement-gradient increment since the last converged "
                 "step, strain and rotation, as DEM cells measure 'maximum strain per update') above this [-] is halved until it does not (at most 30 times; no material "
                 "update is run to check it). The prescribed displacements of a step's first update "
                 "are applied whole (only the free dofs are halved): set the bound above the strain "
                 "they impose. Counted in summary.json (limited_iterates).");
    app::declare(prm, "acceleration memory", "0", Integer(0, 20),
                 "Anderson acceleration of the Newton iteration: the update K^-1 r is extrapolated "
                 "from the last m updates (least squares over their differences); 0: plain Newton. "
                 "For approximate tangents (DEM cells: network stiffness times one secant ratio), "
                 "with which Newton converges only linearly [-].");
    app::declare(prm, "stagnation tolerance", "0", Double(0.0, 1.0),
                 "Acceptance at the noise floor, off at 0: a step whose last iteration reduced ||r|| "
                 "by less than 'stagnation gain' while ||r|| <= this * ||f_int|| is accepted (DEM answers carry "
                 "relaxation noise that no tangent gets below); its imbalance is part of the next "
                 "step's residual, so it does not accumulate. Residuals under this bound never start "
                 "the line search. Counted in summary.json (steps_accepted_at_stagnation) [-].");
    app::declare(prm, "stagnation gain", "0.1", Double(0.0, 1.0),
                 "An iteration that reduces ||r|| by less than this fraction stagnates (see "
                 "'stagnation tolerance') [-].");
    app::declare(prm, "accept after iterations", "0", Integer(0, 1000),
                 "Iteration budget per step, off at 0: from this iteration on, an iterate with "
                 "||r|| <= 'stagnation tolerance' * ||f_int|| is accepted even if Newton has not "
                 "stagnated (one above the bound iterates on). 1: the incremental scheme with "
                 "equilibrium correction, one DEM update per step, its imbalance carried into the "
                 "next step's residual [-].");
    prm.leave_subsection();
    prm.enter_subsection("Load stepping");
    app::declare(prm, "initial step", "0.05", Double(1e-12), "First pseudo-time step [-] (the load program runs over t in [0, 2] or [0, max factor]).");
    app::declare(prm, "minimum step", "1e-4", Double(1e-15), "The run stops cleanly (limit load) when a cut-back goes below this step [-].");
    app::declare(prm, "maximum step", "0.1", Double(1e-12), "Largest step [-].");
    app::declare(prm, "growth factor", "1.5", Double(1.0, 10.0), "Step multiplier after an easy step [-].");
    app::declare(prm, "cut-back factor", "0.5", Double(0.01, 0.99), "Step multiplier after a failed step [-].");
    app::declare(prm, "easy iterations", "4", Integer(1, 100), "A step converged in at most this many Newton iterations is easy [-].");
    app::declare(prm, "extrapolate", "false", Bool(),
                 "Predict each step from the previous step's displacement increment, scaled to the "
                 "step length (linear extrapolation), instead of from the tangent at the committed "
                 "state; not after a corner of the load program, a checkpoint or a repartition.");
    prm.leave_subsection();
    prm.enter_subsection("Linear solver");
    app::declare(prm, "type", "direct", Selection("direct|cg-amg|gmres-amg"),
                 "direct: Amesos KLU (small problems); cg-amg: CG with ML AMG (symmetric tangent: "
                 "elasticity, associated flow); gmres-amg: GMRES with ML AMG (any tangent).");
    app::declare(prm, "relative tolerance", "1e-10", Double(0.0, 1.0), "Iterative solvers: residual reduction [-].");
    app::declare(prm, "maximum iterations", "5000", Integer(1), "Iterative solvers [-].");
    prm.leave_subsection();
    prm.enter_subsection("Output");
    app::declare(prm, "vtu interval", "0", Integer(0), "VTU (PVTU under MPI) every n converged steps [-]; 0: final state only.");
    app::declare(prm, "write vtu", "true", Bool(), "Write VTU/PVTU files and the PVD record.");
    app::declare(prm, "base name", "solution", Anything(), "Stem of the VTU/PVD file names.");
    app::declare(prm, "verbose", "true", Bool(), "Newton residuals of every step on stdout (rank 0).");
    app::declare(prm, "history digits", "10", Integer(6, 17),
                 "Significant digits of the numbers in history.csv [-]; 17 writes every double so that "
                 "it reads back exactly (runs compared bit for bit).");
    app::declare(prm, "gauss point vtu", "true", Bool(),
                 "With every VTU of the mesh (whose stress, strain and material fields are the averages "
                 "over each element's quadrature points), write <base name>_gauss_points_NNNNN.vtu "
                 "(PVTU under MPI; series <base name>_gauss_points.pvd): every quadrature point as a "
                 "vertex at its reference position, with the displacement there, its own stress "
                 "(tension positive) [Pa], strain [-], material fields, rank, cell index and point index.");
    app::declare(prm, "snapshot points", "", Anything(),
                 "material = dem: points [m], written 'x, y; x, y' (x, y, z in 3D), whose nearest "
                 "quadrature point writes its committed DEM cell at each of 'snapshot steps': "
                 "snapshot_KK_grains_NNNNN.vtu (grains: radius [m], velocity [m/s], force [N]) and "
                 "snapshot_KK_network_NNNNN.vtu (contacts and bridges), KK the point's index in this "
                 "list and NNNNN the step, moved so that the grains' centroid sits at that quadrature "
                 "point (they open next to the mesh). Empty: none. Needs 'write vtu'.");
    app::declare(prm, "snapshot steps", "", List(Integer(0)),
                 "Converged load steps at which the 'snapshot points' are written, counted from the "
                 "start of the run (restarts continue the count); 0: the initial state [-].");
    prm.leave_subsection();
  }
  void parse(ParameterHandler &prm)
  {
    prm.enter_subsection("Newton");
    newton.max_iterations        = prm.get_integer("maximum iterations");
    newton.relative_tolerance    = prm.get_double("relative tolerance");
    newton.absolute_tolerance    = prm.get_double("absolute tolerance");
    newton.tangent               = prm.get("tangent") == "consistent" ? fem::NewtonSettings::Tangent::consistent
                                                                      : fem::NewtonSettings::Tangent::step_initial;
    newton.line_search           = prm.get_bool("line search");
    newton.max_line_search_steps = prm.get_integer("line search steps");
    newton.max_iterate_strain    = prm.get_double("maximum iterate strain");
    newton.acceleration_memory   = prm.get_integer("acceleration memory");
    newton.stagnation_tolerance  = prm.get_double("stagnation tolerance");
    newton.stagnation_gain       = prm.get_double("stagnation gain");
    newton.accept_after_iterations = prm.get_integer("accept after iterations");
    prm.leave_subsection();
    if (newton.accept_after_iterations > 0 && !(newton.stagnation_tolerance > 0.0))
      throw dem::InputError("subsection 'Newton': accept after iterations = " +
                            std::to_string(newton.accept_after_iterations) +
                            " needs a stagnation tolerance > 0 (the bound under which an iterate is "
                            "accepted), got 0");
    prm.enter_subsection("Load stepping");
    stepping.initial_step    = prm.get_double("initial step");
    stepping.minimum_step    = prm.get_double("minimum step");
    stepping.extrapolate     = prm.get_bool("extrapolate");
    stepping.maximum_step    = prm.get_double("maximum step");
    stepping.growth_factor   = prm.get_double("growth factor");
    stepping.cutback_factor  = prm.get_double("cut-back factor");
    stepping.easy_iterations = prm.get_integer("easy iterations");
    prm.leave_subsection();
    if (!(stepping.minimum_step <= stepping.initial_step && stepping.initial_step <= stepping.maximum_step))
      throw dem::InputError("subsection 'Load stepping': need minimum step <= initial step <= maximum step, got " +
                            MaterialParameters::prm_value(stepping.minimum_step) + ", " +
                            MaterialParameters::prm_value(stepping.initial_step) + ", " +
                            MaterialParameters::prm_value(stepping.maximum_step));
    prm.enter_subsection("Linear solver");
    const std::string t       = prm.get("type");
    linear.type               = t == "direct" ? fem::LinearSolverSettings::Type::direct
                              : t == "cg-amg" ? fem::LinearSolverSettings::Type::cg_amg
                                              : fem::LinearSolverSettings::Type::gmres_amg;
    linear.relative_tolerance = prm.get_double("relative tolerance");
    linear.max_iterations     = prm.get_integer("maximum iterations");
    prm.leave_subsection();
    prm.enter_subsection("Output");
    output.interval  = prm.get_integer("vtu interval");
    output.write_vtu = prm.get_bool("write vtu");
    output.base_name = prm.get("base name");
    output.verbose   = prm.get_bool("verbose");
    history_digits   = static_cast<int>(prm.get_integer("history digits"));
    output.gauss_points = prm.get_bool("gauss point vtu");
    snapshot_points     = parse_points(prm.get("snapshot points"), "snapshot points");
    for (const auto &v : dealii::Utilities::split_string_list(prm.get("snapshot steps")))
      output.snapshot_steps.push_back(static_cast<unsigned int>(dealii::Utilities::string_to_int(v)));
    if (!snapshot_points.empty() && output.snapshot_steps.empty())
      throw dem::InputError("subsection 'Output': snapshot points = '" + prm.get("snapshot points") +
                            "' with no snapshot steps; allowed: a list of converged load steps (0: the "
                            "initial state), e.g. 'snapshot steps = 0, 10, 20'");
    prm.leave_subsection();
  }
};

void declare_bvp(ParameterHandler &prm)
{
  declare_output_directory(prm, "results/bvp");
  app::declare(prm, "checkpoint interval", "0", Integer(0),
               "Write a checkpoint of the whole state (displacement, every material point with "
               "its DEM cell, contacts and bridges; history.csv) every this many converged load "
               "steps, atomically, to <output directory>/checkpoint.*; 0: none. "
               "'meniscus bvp FILE.prm --restart' continues from the latest complete one. The two "
               "newest sets are kept (checkpoint-N.*, N the converged step, named by "
               "checkpoint.index); each rank file carries a format version and a checksum, and a "
               "damaged or truncated newest set makes --restart use the previous one.");
  app::declare(prm, "maximum wall time", "0", Double(0.0),
               "Stop cleanly after the first converged load step that ends later than this many "
               "seconds after the start [s] (summary.json then says completed = false and why); 0: "
               "no limit. For benchmarks with a time budget.");
  app::declare(prm, "load balancing interval", "0", Integer(0),
               "Every this many converged load steps, compare the ranks' measured cost (the DEM "
               "work of their Gauss points' updates in the last step, or its wall time: 'DEM "
               "cells/load balancing cost'; 1 per point for closed-form laws) and repartition the p4est mesh by these cell weights when the "
               "largest over the mean exceeds 'load balancing threshold'. Material-point states "
               "(DEM cells with their contacts) migrate with their mesh cells. 0: never (the "
               "p4est default, equal cell counts). Repartitioned runs agree with unbalanced ones "
               "to round-off in the assembly order, not bitwise.");
  app::declare(prm, "material threads", "1", Integer(1, 256),
               "Threads per MPI rank that run the Gauss points' material updates (DEM cells) of "
               "each assembly [-]. Points are taken longest first (by their last step's cost) by "
               "whichever thread is free, so a rank's threads finish together however unequal "
               "the cells; the results do not depend on the count (bitwise). Give each thread "
               "a core: ranks x threads <= cores, and with mpiexec unbind the ranks "
               "('mpiexec --bind-to none'; Open MPI binds each of up to two ranks to one core). "
               "On one machine, 1 rank x N threads needs no load balancing or cell migration.");
  app::declare(prm, "load balancing threshold", "1.1", Double(1.0),
               "Imbalance (largest rank cost over the mean, [-]) above which a check repartitions; "
               "1 repartitions at every check.");
  ProblemParameters::declare(prm);
  CompressionParameters::declare(prm);
  FootingSection::declare(prm);
  CutSection::declare(prm);
  MaterialParameters::declare(prm);
  SolverSection::declare(prm);
}

/// The breakpoints (t_k, s_k) of 'load program' (empty text: none), validated against the
/// end of the problem's own program.
std::vector<std::pair<double, double>> parse_load_program(const std::string &text, double own_end)
{
  std::vector<std::pair<double, double>> points;
  if (text.find_first_not_of(" \t") == std::string::npos)
    return points;
  const auto refuse = [&](const std::string &why) {
    return dem::InputError("subsection 'Problem': load program = '" + text + "': " + why);
  };
  for (const std::string &item : dealii::Utilities::split_string_list(text, ','))
    {
      const auto colon = item.find(':');
      double     t = 0, v = 0;
      std::size_t used_t = 0, used_v = 0;
      try
        {
          if (colon == std::string::npos)
            throw std::invalid_argument("no colon");
          const std::string a = dealii::Utilities::trim(item.substr(0, colon));
          const std::string b = dealii::Utilities::trim(item.substr(colon + 1));
          t = std::stod(a, &used_t);
          v = std::stod(b, &used_v);
          if (used_t != a.size() || used_v != b.size())
            throw std::invalid_argument("trailing text");
        }
      catch (const std::exception &)
        {
          throw refuse("'" + item + "' is not a pair t:s of two numbers");
        }
      if (!std::isfinite(t) || !std::isfinite(v))
        throw refuse("'" + item + "' is not finite");
      if (v < 0 || v > own_end * (1 + 1e-12))
        throw refuse("load time " + MaterialParameters::prm_value(v) + " is outside the problem's program [0, " +
                     MaterialParameters::prm_value(own_end) + "]");
      if (!points.empty() && !(t > points.back().first))
        throw refuse("pseudo-times must increase strictly (" + MaterialParameters::prm_value(t) + " after " +
                     MaterialParameters::prm_value(points.back().first) + ")");
      points.emplace_back(t, v);
    }
  if (points.size() < 2 || points.front().first != 0.0 || points.front().second != 0.0)
    throw refuse("it needs at least two pairs and must start at 0:0");
  return points;
}

/// s(t) by linear interpolation between the breakpoints (constant beyond the last one).
double interpolate_load_time(const std::vector<std::pair<double, double>> &points, double t)
{
  const auto upper = std::upper_bound(points.begin(), points.end(), t,
                                      [](double x, const std::pair<double, double> &p) { return x < p.first; });
  if (upper == points.begin())
    return points.front().second;
  if (upper == points.end())
    return points.back().second;
  const auto lower = upper - 1;
  const double f = (t - lower->first) / (upper->first - lower->first);
  return lower->second + f * (upper->second - lower->second);
}

std::string csv_line(const std::vector<double> &v, int digits)
{
  std::ostringstream os;
  os.precision(digits);
  for (std::size_t i = 0; i < v.size(); ++i)
    os << (i ? "," : "") << v[i];
  return os.str() + "\n";
}

/// A warning (not an error: the run is correct, only slower) when the material threads cannot
/// each have a core: fewer cores allowed to this process than threads (a rank bound to one
/// core), or more threads on this machine than it has cores.
void warn_if_oversubscribed(unsigned int threads)
{
  if (threads <= 1)
    return;
  cpu_set_t allowed;
  const int own_cores = sched_getaffinity(0, sizeof(allowed), &allowed) == 0 ? CPU_COUNT(&allowed) : 0;
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int ranks_here = 1;
  MPI_Comm_size(node, &ranks_here);
  MPI_Comm_free(&node);
  const unsigned int cores = std::thread::hardware_concurrency();
  std::ostringstream why;
  if (own_cores > 0 && static_cast<unsigned int>(own_cores) < threads)
    why << "this rank may run on " << own_cores << " core(s) only (with mpiexec: --bind-to none)";
  else if (cores > 0 && threads * static_cast<unsigned int>(ranks_here) > cores)
    why << ranks_here << " rank(s) x " << threads << " threads on a machine of " << cores << " cores";
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank == 0 && !why.str().empty())
    std::cerr << "meniscus bvp: warning: 'material threads' = " << threads << ", but " << why.str()
              << ": the threads share cores (the same results; for the speed see the README, section MPI)\n";
}

template <int dim>
int run_dim(ParameterHandler &prm, const std::string &dir, const ProblemParameters &problem_prm,
            const MaterialParameters &material, const SolverSection &solver,
            std::chrono::steady_clock::time_point t0, const RunContext &context)
{
  const bool root = dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0;
  CompressionParameters compression;
  FootingSection        footing;
  CutSection            cut;
  compression.parse(prm);
  footing.parse(prm);
  cut.parse(prm);
  compression.mesh_file = footing.mesh_file = cut.mesh_file = problem_prm.mesh_file;
  footing.density = cut.density = material.density;
  footing.gravity = cut.gravity = problem_prm.gravity;

  fem::BoundaryValueProblem<dim> bvp;
  std::vector<std::string>       header;
  const auto                     factory = material_factory<dim>(material);
  if constexpr (dim == 2)
    {
      if (problem_prm.type == "footing")
        bvp = fem::strip_footing(footing, factory), header = fem::footing_history_header();
      else if (problem_prm.type == "vertical-cut")
        bvp = fem::vertical_cut(cut, factory), header = fem::cut_history_header();
      else
        bvp = fem::compression_test<2>(compression, factory), header = fem::compression_history_header();
    }
  else
    bvp = fem::compression_test<3>(compression, factory), header = fem::compression_history_header();

  if (material.name == "dem" && problem_prm.type != "footing" && problem_prm.type != "vertical-cut")
    {
      // DEM cells are prepared at their confining pressure, so the specimen is in equilibrium
      // under the full lateral pressure from the start: apply it at once, and use the whole
      // pseudo-time for the axial compression (no confinement phase to ramp).
      const double pc = compression.confining_pressure, strain = compression.final_axial_strain,
                   height = compression.height, end = bvp.end_time;
      for (auto &tc : bvp.tractions)
        tc.traction = [pc](const dealii::Point<dim> &, const dealii::Tensor<1, dim> &n, double) { return -pc * n; };
      for (auto &dc : bvp.displacements)
        if (dc.boundary == fem::boundary::top && dc.component == dim - 1)
          dc.value = [=](const dealii::Point<dim> &, double t) { return -strain * height * t / end; };
    }

  if (material.name == "dem" && problem_prm.type == "footing")
    {
      // The cells are prepared at an isotropic pressure q, held by the supports and by a
      // surcharge q on the surface: on the footing's faces too until the footing's displacement
      // condition takes over (the load time it becomes active after), when its reaction starts
      // from q B / 2. With gravity, the layer weighs its cells' own bulk density rho_b from the
      // start and the cells begin in the geostatic state p(y) = q + rho_b g (D - y) (earth
      // pressure coefficient 1), in equilibrium with the weight, q and the rollers; g = 0 gives a
      // weightless layer at p = q.
      const double q = material.dem_cells->preparation_pressure, g = problem_prm.gravity;
      const double rho_b = start_dem_soil_geostatic(material, problem_prm.type, q, g, footing.depth);
      if (g > 0.0)
        {
          footing.density = rho_b;
          bvp.body_force  = [=](const dealii::Point<dim> &, double) {
            dealii::Tensor<1, dim> f;
            f[dim - 1] = -rho_b * g;
            return f;
          };
        }
      double pushed = std::numeric_limits<double>::infinity();
      for (const auto &c : bvp.displacements)
        if (c.boundary == fem::boundary::footing)
          pushed = std::min(pushed, c.active_after);
      using Normal = dealii::Tensor<1, dim>;
      bvp.tractions.push_back({fem::boundary::top, [q](const dealii::Point<dim> &, const Normal &n, double) { return -q * n; }});
      bvp.tractions.push_back({fem::boundary::footing, [q, pushed](const dealii::Point<dim> &, const Normal &n, double s) {
                                 return s > pushed ? Normal() : Normal(-q * n);
                               }});
    }

  if (material.name == "dem" && problem_prm.type == "vertical-cut")
    {
      // A DEM soil weighs its cells' own bulk density, and starts in the geostatic state of the
      // uncut ground (earth pressure coefficient 1, which the cells are prepared in): p(y) = q +
      // rho_b g (H - y) is in equilibrium with the weight, the surcharge q on top, the supports,
      // and a support p(y) on the face x = 0 from the soil that is to be excavated. s in [0, 1]
      // removes that support at the real weight; s > 1 multiplies gravity by s.
      if (!(cut.surcharge > 0.0))
        throw dem::InputError("subsection 'Vertical cut': surcharge = " + MaterialParameters::prm_value(cut.surcharge) +
                              " Pa with material = dem; allowed: > 0 (the shallowest cells need a confining pressure)");
      const double q = cut.surcharge, g = problem_prm.gravity, H = cut.height;
      const double rho_b = start_dem_soil_geostatic(material, problem_prm.type, q, g, H);
      cut.density        = rho_b;
      const auto geostatic = material.dem_cells->initial_pressure;
      using Normal = dealii::Tensor<1, dim>;
      bvp.body_force = [=](const dealii::Point<dim> &, double s) {
        Normal f;
        f[dim - 1] = -rho_b * g * std::max(1.0, s);
        return f;
      };
      bvp.tractions.push_back({fem::boundary::left, [geostatic](const dealii::Point<dim> &x, const Normal &n, double s) {
                                 return Normal(-(1.0 - std::min(s, 1.0)) * geostatic(dealii::Point<3>(x[0], x[1], 0.0)) * n);
                               }});
    }

  // The load program: the problem's loads at s(t); the run covers the program's pseudo-time.
  const double own_end = bvp.end_time;
  const auto   program = parse_load_program(problem_prm.load_program, own_end);
  if (!program.empty())
    {
      bvp.end_time  = program.back().first;
      bvp.load_time = [program](double t) { return interpolate_load_time(program, t); };
      for (const auto &point : program)
        bvp.breakpoints.push_back(point.first);
    }
  if (material.name == "dem")
    {
      // A water content that follows t is checked over the whole program before any cell exists.
      std::vector<double> times;
      for (int k = 0; k <= 200; ++k)
        times.push_back(bvp.end_time * k / 200.0);
      for (const auto &p : program)
        times.push_back(p.first);
      material.dem_cells->set_check_times(std::move(times));
    }

  fem::OutputSettings output = solver.output;
  output.directory           = output.write_vtu ? dir : std::string();
  // The problem is owned here so that an exception can destroy it before travelling on: a
  // deal.II TimerOutput destroyed during unwinding prints a note about skipping its MPI summary,
  // and a user should see only the error message.
  auto problem_owner = std::make_unique<fem::QuasiStaticProblem<dim>>(
    MPI_COMM_WORLD, bvp, fem::FiniteElementSettings{problem_prm.fe_degree, problem_prm.quadrature_points},
    solver.newton, solver.stepping, solver.linear, output);
  auto &problem = *problem_owner;
  problem.set_material_threads(static_cast<unsigned int>(prm.get_integer("material threads")));
  warn_if_oversubscribed(problem.material_threads());
  try
    {
      // With a load program the history also shows the pseudo-time t and the load time s (the
      // problem's own columns are those of its program at s), and, for DEM cells whose water content
      // follows t, w(t) at the origin.
      const bool water_follows_time = material.name == "dem" && material.dem_cells->water_follows_time;
      if (material.name == "dem" && problem_prm.type == "vertical-cut")
        header.push_back("excavated_fraction [-]");
      if (!program.empty())
        header.insert(header.end(), {"program_time [-]", "load_time [-]"});
      if (water_follows_time)
        header.push_back("water_content_at_origin [-]");
      std::string history;
      for (std::size_t i = 0; i < header.size(); ++i)
        history += (i ? "," : "") + header[i];
      history += "\n";
      double peak = 0; // largest axial deviator, footing pressure or gravity factor reached
      problem.on_step = [&](double t) {
        const double        s = problem.load_time(t);
        std::vector<double> row;
        if constexpr (dim == 2)
          {
            if (problem_prm.type == "footing")
              row = fem::footing_history_row(problem, footing, s), peak = std::max(peak, row[2]);
            else if (problem_prm.type == "vertical-cut")
              {
                row = fem::cut_history_row(problem, cut, s), peak = s;
                if (material.name == "dem") // the excavation, then gravity factor s (see above)
                  {
                    row[0] = std::max(1.0, s);
                    row[1] = cut.density * problem_prm.gravity * row[0];
                    row.push_back(std::min(s, 1.0));
                  }
              }
            else
              row = fem::compression_history_row<2>(problem, compression, s), peak = std::max(peak, row[5]);
          }
        else
          row = fem::compression_history_row<3>(problem, compression, s), peak = std::max(peak, row[5]);
        if (material.name == "dem" && problem_prm.type != "footing" && problem_prm.type != "vertical-cut")
          row[1] = compression.final_axial_strain * s / own_end; // axial loading over all of s (see above)
        if (!program.empty())
          row.insert(row.end(), {t, s});
        if (water_follows_time)
          row.push_back(material.dem_cells->water_content({0.0, 0.0, 0.0}, t));
        history += csv_line(row, solver.history_digits);
        if (root)
          io::write_file_atomically(dir + "/history.csv", history);
      };
      // Checkpoints. Set N (N = converged load steps so far) is <dir>/checkpoint-N.RANK.checkpoint
      // (per-rank files with format version and checksum, written by the problem) plus
      // <dir>/checkpoint-N.history.csv (rank 0); then <dir>/checkpoint.index (atomic) names the
      // latest and the previous complete set, and older sets are removed. A crash at any point
      // leaves the index naming two complete sets (or one). `--restart` takes the latest set that
      // verifies, falling back to the previous one if the latest is damaged or truncated, and keeps
      // only history rows at or before the restored time.
      const std::string  index_file = dir + "/checkpoint.index";
      const unsigned int interval   = prm.get_integer("checkpoint interval");
      const auto set_name = [&dir](unsigned int n) {
        std::ostringstream os;
        os << dir << "/checkpoint-" << std::setw(6) << std::setfill('0') << n;
        return os.str();
      };
      // (sequence, number of ranks) of the sets the index names, newest first
      std::vector<std::pair<unsigned int, unsigned int>> sets;
      const auto read_index = [&]() {
        sets.clear();
        std::ifstream in(index_file);
        std::string   line;
        if (!in || !std::getline(in, line) || line != "meniscus checkpoint index 1")
          return false;
        while (std::getline(in, line))
          {
            std::istringstream is(line);
            std::string        which;
            unsigned int       n = 0, ranks = 0;
            if (!(is >> which >> n >> ranks) || (which != "latest" && which != "previous"))
              return false;
            sets.emplace_back(n, ranks);
          }
        return !sets.empty();
      };
      if (context.restart)
        {
          if (!read_index())
            throw dem::InputError("bvp --restart: " + index_file +
                                  " is missing or unreadable: no checkpoint to restart from (was "
                                  "'checkpoint interval' > 0 in the earlier run?)");
          std::string reasons;
          bool        restored = false;
          for (std::size_t k = 0; k < sets.size() && !restored; ++k)
            {
              const std::string set = set_name(sets[k].first);
              std::string       why;
              try
                {
                  why = problem.verify_checkpoint(set);
                }
              catch (const fem::CheckpointVersionError &e)
                {
                  throw dem::InputError(std::string("bvp --restart: ") + e.what());
                }
              if (why.empty() && !std::filesystem::is_regular_file(set + ".history.csv"))
                why = set + ".history.csv is missing";
              if (!why.empty())
                {
                  if (root)
                    std::cerr << "bvp --restart: " << why
                              << (k + 1 < sets.size() ? "; falling back to the previous checkpoint\n" : "\n");
                  reasons += (reasons.empty() ? "" : "; ") + why;
                  continue;
                }
              try
                {
                  problem.load_checkpoint(set);
                }
              catch (const std::runtime_error &e)
                {
                  throw dem::InputError(std::string("bvp --restart: ") + e.what());
                }
              std::ifstream is(set + ".history.csv");
              std::string   line, kept;
              std::getline(is, line); // header
              kept = line + "\n";
              // One row per converged step: keep as many as the checkpoint had done (the first
              // column need not be monotonic under a load program that unloads).
              for (unsigned int n = 0; n < problem.steps_done() && std::getline(is, line);)
                if (!line.empty())
                  kept += line + "\n", ++n;
              history = kept;
              // history.csv describes the restored state at once (a run that wrote past the
              // checkpoint, then failed, must not leave its rows behind)
              if (root)
                io::write_file_atomically(dir + "/history.csv", history);
              if (root)
                std::cout << "bvp: restarting from the checkpoint at t = " << problem.time() << " ("
                          << set << ", step " << problem.steps_done() << ")\n";
              restored = true;
              // The damaged newer set is no longer named; the next checkpoint overwrites it.
              sets.resize(k + 1);
            }
          if (!restored)
            throw dem::InputError("bvp --restart: no usable checkpoint in " + dir + ": " + reasons);
        }
      const auto write_checkpoint = [&]() {
        const unsigned int n     = problem.steps_done();
        const unsigned int ranks = dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD);
        const std::string  set   = set_name(n);
        problem.save_checkpoint(set); // collective; throws on every rank if any rank failed
        // Every rank computes the same index (the set list is the same everywhere); rank 0 writes.
        std::vector<std::pair<unsigned int, unsigned int>> named{{n, ranks}};
        for (const auto &s : sets)
          if (s.first != n)
            {
              named.push_back(s);
              break;
            }
        std::string error;
        if (root)
          try
            {
              io::write_file_atomically(set + ".history.csv", history);
              std::ostringstream os;
              os << "meniscus checkpoint index 1\n";
              for (std::size_t k = 0; k < named.size(); ++k)
                os << (k == 0 ? "latest " : "previous ") << named[k].first << " " << named[k].second << "\n";
              io::write_file_atomically(index_file, os.str());
              // Only now, with the index naming the two newest sets, may older ones go.
              for (const auto &s : sets)
                if (std::find(named.begin(), named.end(), s) == named.end())
                  {
                    std::error_code ec;
                    for (unsigned int r = 0; r < s.second; ++r)
                      std::filesystem::remove(set_name(s.first) + "." + std::to_string(r) + ".checkpoint", ec);
                    std::filesystem::remove(set_name(s.first) + ".history.csv", ec);
                  }
            }
          catch (const std::exception &e)
            {
              error = e.what();
            }
        if (dealii::Utilities::MPI::max(error.empty() ? 0 : 1, MPI_COMM_WORLD))
          throw std::runtime_error("checkpoint " + set + " could not be completed" +
                                   (error.empty() ? "" : ": " + error) + "; the previous checkpoint is intact");
        sets = named;
      };

      // Wall time of every converged load step (from the end of the previous one, so cut-backs
      // count where they happen) and per Newton iteration of that step.
      std::vector<double> step_wall, iteration_wall;
      auto last_step_end = std::chrono::steady_clock::now();
      {
        const auto history_on_step = problem.on_step;
        problem.on_step = [&, history_on_step](double t) {
          history_on_step(t);
          const auto now = std::chrono::steady_clock::now();
          const double s = std::chrono::duration<double>(now - last_step_end).count();
          last_step_end = now;
          step_wall.push_back(s);
          iteration_wall.push_back(s / std::max<std::size_t>(1, problem.residual_history().back().size()));
        };
      }
      // Load balancing between load steps, before the checkpoint so that a checkpoint records the
      // partition the next step runs on. Measured imbalance (largest over mean of the ranks' DEM
      // wall time in the step) is recorded for every step, before any repartition of that step.
      const unsigned int  balance_interval  = prm.get_integer("load balancing interval");
      const double        balance_threshold = prm.get_double("load balancing threshold");
      std::vector<double> measured_imbalance;
      const auto user_on_step = problem.on_step;
      problem.on_step = [&, user_on_step](double t) {
        user_on_step(t);
        measured_imbalance.push_back(problem.imbalance());
        if (balance_interval > 0 && problem.steps_done() % balance_interval == 0)
          problem.balance_load(balance_threshold);
        if (interval > 0 && problem.steps_done() % interval == 0)
          write_checkpoint();
      };
      bool stalled = false;
      problem.checkpoint_hook = [&](double t) {
        stalled = true;
        if (root)
          std::cout << "bvp: no equilibrium beyond t = " << t
                    << "; the last converged state is the limit state if the load had levelled off"
                    << (material.name == "dem" ? ", else Newton met the noise floor of the DEM answers (see the "
                                                 "residuals; a looser tolerance or larger cells)"
                                               : "")
                    << "\n";
      };

      if (const double budget = prm.get_double("maximum wall time"); budget > 0)
        problem.stop_requested = [budget, t0]() {
          // rank 0's clock decides, so that every rank stops after the same step
          double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          elapsed = dealii::Utilities::MPI::broadcast(MPI_COMM_WORLD, elapsed, 0);
          return elapsed > budget;
        };
      // A DEM problem starts from its cells' prepared stresses: how far that state is from
      // equilibrium under the loads at t = 0 (the scale is the cells' relaxation tolerance).
      double initial_out_of_balance = -1;
      if (material.name == "dem" && !context.restart)
        {
          initial_out_of_balance = problem.out_of_balance(0.0);
          if (root)
            std::cout << "bvp: the initial state is out of balance by " << 100 * initial_out_of_balance
                      << " % of the internal force\n";
        }
      last_step_end     = std::chrono::steady_clock::now();
      const auto result = problem.run();
      if (root)
        problem.timer().print_summary();

      io::Json r;
      r.set("problem", problem_prm.type);
      r.set("dimension", dim);
      r.set("material", material.name);
      r.set("cells", static_cast<long>(problem.triangulation().n_global_active_cells()));
      r.set("dofs", static_cast<long>(problem.n_dofs()));
      r.set("mpi_ranks", static_cast<long>(dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD)));
      r.set("material_threads", static_cast<long>(problem.material_threads()));
      r.set("completed", result.completed);
      r.set("stopped_at_minimum_step", stalled);
      r.set("stop_reason", result.stop_reason);
      r.set("final_pseudo_time", result.final_time);
      r.set("steps", static_cast<long>(result.steps));
      r.set("cutbacks", static_cast<long>(result.cutbacks));
      r.set("newton_iterations", static_cast<long>(result.newton_iterations));
      r.set("steps_accepted_at_stagnation", static_cast<long>(result.steps_accepted_at_stagnation));
      r.set("largest_accepted_residual", result.largest_accepted_residual);
      r.set("failed_material_updates", static_cast<long>(result.failed_material_updates));
      r.set("limited_iterates", static_cast<long>(result.limited_iterates));
      r.set("sign_convention", "history.csv: compression positive (soil mechanics); VTU stress: tension positive");
      if (problem_prm.type == "footing")
        {
          r.set("peak_footing_pressure_Pa", peak);
          if (material.name == "dem" && problem_prm.gravity > 0.0)
            r.set("cells_bulk_density_kg_per_m3", footing.density);
          if (material.name == "drucker-prager" && material.dp.friction_angle == 0 && material.dp.cohesion > 0)
            r.set("peak_pressure_over_prandtl", peak / ((2 + M_PI) * material.dp.cohesion));
        }
      else if (problem_prm.type == "vertical-cut")
        {
          // DEM: s in [0, 1] is the excavation at the real weight, then the gravity factor is s.
          const bool   dem_cut = material.name == "dem";
          const double s       = problem.load_time(result.final_time);
          const double factor  = dem_cut ? std::max(1.0, s) : s;
          const double gamma   = cut.density * problem_prm.gravity * factor;
          r.set("last_converged_gravity_factor", factor);
          r.set("critical_unit_weight_N_per_m3", gamma);
          if (material.name == "drucker-prager" && material.dp.cohesion > 0)
            r.set("stability_number_gamma_H_over_c", gamma * cut.height / material.dp.cohesion);
          if (dem_cut)
            {
              r.set("cells_bulk_density_kg_per_m3", cut.density);
              r.set("excavated_fraction", std::min(s, 1.0));
              r.set("stands_at_real_weight", s >= 1.0);
            }
          // Rankine (active pressure with tension, on the whole height; surcharge q): the cut needs a
          // face support fraction Ka - 2 c sqrt(Ka) / (q + gamma H / 2) of the geostatic p(y) at the
          // real weight, and without support stands up to the gravity factor
          // (4 c sqrt(Kp) - 2 q) / (rho g H).
          double c = cut.reference_cohesion, phi = cut.reference_friction_angle;
          if (material.name == "drucker-prager")
            c = material.dp.cohesion, phi = material.dp.friction_angle;
          if (c >= 0)
            {
              const double Ka = (1 - std::sin(phi)) / (1 + std::sin(phi)), weight = cut.density * problem_prm.gravity;
              const double H  = cut.height, q = cut.surcharge;
              r.set("rankine_critical_gravity_factor", (4 * c / std::sqrt(Ka) - 2 * q) / (weight * H));
              r.set("rankine_critical_height_m", (4 * c / std::sqrt(Ka) - 2 * q) / weight);
              if (dem_cut)
                r.set("rankine_face_support_at_collapse", Ka - 2 * c * std::sqrt(Ka) / (q + weight * H / 2));
            }
        }
      else
        r.set("peak_deviator_stress_Pa", peak);
      if (initial_out_of_balance >= 0)
        r.set("initial_out_of_balance", initial_out_of_balance);
      if (material.name == "dem")
        {
          // Cost figures of the DEM cells, gathered over all ranks.
          const auto &st = coupling::dem_update_stats();
          const auto walls = dealii::Utilities::MPI::gather(MPI_COMM_WORLD, st.wall_s);
          const auto steps = dealii::Utilities::MPI::gather(MPI_COMM_WORLD, st.steps);
          std::vector<double> w, n, relax;
          for (const auto &v : walls)
            w.insert(w.end(), v.begin(), v.end());
          for (const auto &v : steps)
            n.insert(n.end(), v.begin(), v.end());
          for (const auto &v : dealii::Utilities::MPI::gather(MPI_COMM_WORLD, st.relax_steps))
            relax.insert(relax.end(), v.begin(), v.end());
          const long unrelaxed = dealii::Utilities::MPI::sum(static_cast<long>(st.unrelaxed), MPI_COMM_WORLD);
          const long reused = dealii::Utilities::MPI::sum(static_cast<long>(st.reused), MPI_COMM_WORLD);
          const long tangent_answers = dealii::Utilities::MPI::sum(static_cast<long>(st.tangent_answers), MPI_COMM_WORLD);
          const long skipping_answers = dealii::Utilities::MPI::sum(static_cast<long>(st.skipping_answers), MPI_COMM_WORLD);
          const long skipped_steps = dealii::Utilities::MPI::sum(static_cast<long>(st.skipped_steps), MPI_COMM_WORLD);
          const long surrogate_answers =
            dealii::Utilities::MPI::sum(static_cast<long>(st.surrogate_answers), MPI_COMM_WORLD);
          const long rechecks = dealii::Utilities::MPI::sum(static_cast<long>(st.rechecks), MPI_COMM_WORLD);
          const long largest_cell =
            dealii::Utilities::MPI::max(static_cast<long>(st.largest_cell_grains), MPI_COMM_WORLD);
          std::vector<double> recheck;
          for (const auto &v : dealii::Utilities::MPI::gather(MPI_COMM_WORLD, st.recheck_errors))
            recheck.insert(recheck.end(), v.begin(), v.end());
          double dem_total = 0;
          for (double x : w)
            dem_total += x;
          const double dem_max_rank = dealii::Utilities::MPI::max(
            std::accumulate(st.wall_s.begin(), st.wall_s.end(), 0.0), MPI_COMM_WORLD);
          io::Json c;
          if (root && !w.empty() && !step_wall.empty())
            {
              auto quantile = [](std::vector<double> v, double q) {
                const auto k = static_cast<std::size_t>(q * (v.size() - 1));
                std::nth_element(v.begin(), v.begin() + k, v.end());
                return v[k];
              };
              auto median = [](std::vector<double> v) {
                std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
                return v[v.size() / 2];
              };
              const double run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
              c.set("cell_updates", static_cast<long>(w.size()));
              c.set("material_point_updates", static_cast<long>(w.size()) + reused + tangent_answers + skipping_answers);
              c.set("updates_reused", static_cast<long>(reused));
              c.set("updates_answered_from_tangent", static_cast<long>(tangent_answers));
              c.set("exact_rechecks", static_cast<long>(result.exact_rechecks));
              c.set("failed_rechecks", static_cast<long>(result.failed_rechecks));
              c.set("largest_cell_grains", largest_cell);
              c.set("reuse_unchanged_increment", material.dem_cells->settings->reuse_unchanged_increment);
              c.set("tangent_answer_tolerance", material.dem_cells->settings->tangent_answer_tolerance);
              const auto &ps = *material.dem_cells->settings;
              c.set("skip_strain_tolerance", ps.skip_strain_tolerance);
              c.set("surrogate_yield_ratio", ps.surrogate_yield_ratio);
              if (ps.surrogate_yield_ratio > 0)
                {
                  c.set("surrogate_cohesion_Pa", ps.surrogate_cohesion);
                  c.set("surrogate_friction_angle_deg", ps.surrogate_friction_angle * 180.0 / M_PI);
                  c.set("surrogate_answers", surrogate_answers);
                }
              if (ps.skip_strain_tolerance > 0 || ps.surrogate_yield_ratio > 0)
                {
                  c.set("skip_error_tolerance", ps.skip_error_tolerance);
                  c.set("maximum_skipped_steps", static_cast<long>(ps.max_skipped_steps));
                  c.set("updates_answered_by_skipping", skipping_answers);
                  c.set("point_steps_skipped", skipped_steps);
                  c.set("skip_rechecks", rechecks);
                  c.set("skip_forced_rechecks", static_cast<long>(recheck.size()));
                  if (!recheck.empty())
                    {
                      c.set("skip_forced_recheck_error_median", median(recheck));
                      c.set("skip_forced_recheck_error_max", *std::max_element(recheck.begin(), recheck.end()));
                    }
                }
              c.set("wall_s_per_load_step_median", median(step_wall));
              c.set("wall_s_per_load_step_max", *std::max_element(step_wall.begin(), step_wall.end()));
              c.set("wall_s_per_newton_iteration_median", median(iteration_wall));
              c.set("wall_s_per_newton_iteration_max", *std::max_element(iteration_wall.begin(), iteration_wall.end()));
              c.set("cell_update_wall_s_median", median(w));
              c.set("cell_update_wall_s_max", *std::max_element(w.begin(), w.end()));
              c.set("dem_steps_per_update_median", median(n));
              c.set("dem_steps_per_update_max", *std::max_element(n.begin(), n.end()));
              // Where the DEM steps go: the mean against the median shows the weight of the
              // long updates (large increments of band cells, relaxations that run to the cap).
              const double steps_sum = std::accumulate(n.begin(), n.end(), 0.0);
              c.set("dem_steps_per_update_mean", steps_sum / n.size());
              c.set("dem_steps_per_update_p90", quantile(n, 0.9));
              if (!n.empty())
                {
                  // The longest tenth of the updates (in biaxial_512, the shear band's cells
                  // with their large increments and long relaxations) against all of them.
                  std::vector<double> longest(n);
                  const auto tenth = static_cast<std::ptrdiff_t>(std::ceil(0.1 * longest.size()));
                  std::nth_element(longest.begin(), longest.begin() + tenth - 1, longest.end(), std::greater<>());
                  c.set("share_of_dem_steps_in_longest_tenth_of_updates",
                        std::accumulate(longest.begin(), longest.begin() + tenth, 0.0) / std::max(steps_sum, 1.0));
                }
              c.set("share_of_dem_steps_in_relaxation",
                    std::accumulate(relax.begin(), relax.end(), 0.0) / std::max(steps_sum, 1.0));
              c.set("share_of_updates_unrelaxed", double(unrelaxed) / w.size());
              c.set("cell_update_wall_s_mean", dem_total / w.size());
              c.set("dem_wall_s_sum_over_ranks", dem_total);
              c.set("dem_wall_s_busiest_rank", dem_max_rank);
              // With material threads the DEM wall times of a rank add up over its threads: the
              // share is of the threads' time (threads x wall), 1 when every thread ran DEM all along.
              c.set("share_of_wall_time_in_dem_busiest_rank", dem_max_rank / (run_s * problem.material_threads()));
              c.set("wall_s_per_load_step", run_s / std::max(1u, result.steps));
              c.set("wall_s_per_newton_iteration", run_s / std::max(1u, result.newton_iterations));
              c.set("newton_iterations_per_step", double(result.newton_iterations) / std::max(1u, result.steps));
            }
          r.set("dem_costs", c);
        }
      {
        // Load balancing: every repartition with the imbalance of the measured costs before and
        // after it, and the measured imbalance of every step (before that step's repartition).
        io::Json lb;
        lb.set("interval", static_cast<long>(balance_interval));
        lb.set("threshold", balance_threshold);
        lb.set("repartitions", static_cast<long>(problem.balance_log().size()));
        std::ostringstream events, per_step;
        for (const auto &e : problem.balance_log())
          events << (events.tellp() > 0 ? "; " : "") << "t=" << e.time << ": " << e.imbalance_before << " -> "
                 << e.imbalance_after;
        for (const double x : measured_imbalance)
          per_step << (per_step.tellp() > 0 ? " " : "") << x;
        lb.set("events", events.str());
        lb.set("measured_imbalance_per_step", per_step.str());
        r.set("load_balancing", lb);
      }
      io::Json timing;
      for (const auto &[section, seconds] : problem.timer().get_summary_data(dealii::TimerOutput::total_wall_time))
        timing.set(section + " [s]", seconds);
      r.set("timing", timing);
      {
        // The sections above are the slowest rank's (deal.II synchronises them); waiting and
        // communication are measured per rank (the busiest rank waits least): both ends.
        const auto &pt = problem.parallel_times();
        io::Json    parallel;
        for (const auto &[name, x] : {std::pair<std::string, double>{"assembly: wait for the slower rank", pt.waiting},
                                      {"assembly: communication", pt.communication},
                                      {"assembly: material threads idle, summed over threads", pt.idle_threads}})
          {
            parallel.set(name + ", max over ranks [s]", dealii::Utilities::MPI::max(x, MPI_COMM_WORLD));
            parallel.set(name + ", min over ranks [s]", dealii::Utilities::MPI::min(x, MPI_COMM_WORLD));
          }
        r.set("timing_across_ranks", parallel);
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (root)
        {
          write_summary(dir, "bvp", prm, wall, r);
          std::cout << "bvp: " << bvp.name << ", " << result.steps << " steps, " << result.cutbacks << " cut-backs, "
                    << result.newton_iterations << " Newton iterations, " << wall << " s; " << result.stop_reason
                    << "\nresults in " << dir << "/ (history.csv, summary.json"
                    << (output.directory.empty() ? "" : ", " + output.base_name + ".pvd") << ")\n";
        }
      // Stopping at the limit load is an answer, not a failure: exit 0 either way.
      return 0;
    }
  catch (...)
    {
      const auto error = std::current_exception();
      problem_owner.reset();
      std::rethrow_exception(error);
    }
}

int run(ParameterHandler &prm, const RunContext &context)
{
  const auto t0 = std::chrono::steady_clock::now();
  std::string dir = prm.get("output directory");
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    prepare_output_directory(dir);
  MPI_Barrier(MPI_COMM_WORLD);
  dir = prepare_output_directory(dir);
  ProblemParameters problem;
  problem.parse(prm);
  SolverSection solver;
  solver.parse(prm);
  prm.enter_subsection("Material");
  solver.set_snapshot_points(problem.type == "triaxial" ? 3 : 2, prm.get("material"));
  prm.leave_subsection();
  MaterialParameters material;
  material.parse(prm);
  try
    {
      return problem.type == "triaxial" ? run_dim<3>(prm, dir, problem, material, solver, t0, context)
                                        : run_dim<2>(prm, dir, problem, material, solver, t0, context);
    }
  catch (const std::invalid_argument &e)
    {
      // Material constructors and mesh reading reject bad values this way.
      throw dem::InputError(std::string("bvp: ") + e.what());
    }
}
} // namespace

Command bvp_command()
{
  Command c;
  c.name    = "bvp";
  c.summary = "quasi-static FEM boundary problem: biaxial, strip footing, vertical cut, triaxial";
  c.declare = declare_bvp;
  c.run     = run;
  return c;
}
} // namespace meniscus::app
