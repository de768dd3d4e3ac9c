#include "coupling/app/dem_parameters.h"

#include <cmath>
#include <sstream>

#include "coupling/app/output.h"

namespace meniscus::app
{
using dealii::ParameterHandler;
using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::FileName;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;

void declare_dem_material(ParameterHandler &prm)
{
  prm.enter_subsection("Material");
  declare(prm, "density", "2600", Double(1e-300),
          "Grain density rho_s [kg/m^3]. A 'sphere file' whose lines have a fifth number gives each "
          "grain its own density; rho_s is then their mean over the solid (sum m / sum V), used by "
          "the water content and the inertial number.");
  declare(prm, "normal stiffness", "1e4", Double(1e-300),
                    "k_n of the linear normal spring (seed paper eq. 1) [N/m].");
  declare(prm, "restitution coefficient", "0.5", Double(1e-6, 1.0),
                    "Normal restitution e in (0,1]; sets the dashpot gamma_n = 2 zeta sqrt(m_eff k_n), "
                    "zeta = -ln e / sqrt(pi^2 + ln^2 e) [-].");
  declare(prm, "damping ratio", "-1", Double(-1.0, 1.0),
                    "zeta given directly [-]; -1 = from the restitution coefficient.");
  declare(prm, "friction coefficient", "0.4", Double(0.0), "Grain Coulomb friction mu [-].");
  declare(prm, "tangential law", "cundall-strack", Selection("cundall-strack|viscous-coulomb"),
                    "cundall-strack: incremental spring k_t with Coulomb cap (unloading, tangents); "
                    "viscous-coulomb: the seed paper's eq. 2, f_t = min(gamma_t |v_s|, mu f_n).");
  declare(prm, "tangential stiffness ratio", "0.285714285714", Double(0.0),
                    "k_t / k_n of the Cundall-Strack spring [-] (2/7 by default).");
  declare(prm, "tangential viscosity", "0.5", Double(0.0),
                    "gamma_t of the viscous-regularised Coulomb law [N s/m]. Coulomb sliding is "
                    "reached for |v_s| > mu f_n / gamma_t. Integrated explicitly it needs "
                    "dt <= m_min / (14 gamma_t) (m_min: the lightest grain), beyond which the contacts "
                    "chatter at the Coulomb cap: a time step factor above that is refused.");
  declare(prm, "surface tension", "0.073", Double(0.0), "Liquid surface tension gamma [N/m].");
  declare(prm, "contact angle", "0", Double(0.0, 1.5707963),
                    "Liquid-solid contact angle theta [rad].");
  declare(prm, "water density", "1000", Double(1e-300), "Liquid density rho_w [kg/m^3].");
  declare(prm, "water content", "0", Double(0.0, 1.0),
                    "Initial water content w = m_w / m_s [-] set after preparation (0 = dry, no "
                    "capillary code runs). Pendular regime: w <= 0.05; above it a warning is printed "
                    "(bridges merge into clusters the pairwise law does not describe).");
  declare(prm, "water rule", "free water", Selection("free water|redistribute|fixed share"),
                    "What a bridge formed after wetting receives (at wetting, both share the water "
                    "over the contacts in proportion to R_i + R_j). free water: the share from the "
                    "water of broken bridges, no bridge when that is short; redistribute: every new "
                    "contact forms a bridge, and the total water is shared again over all bridges "
                    "at each neighbour-list rebuild (the seed paper's global management at all times); "
                    "fixed share: every new contact forms a bridge of the wetting's share, volumes "
                    "never change, and the water in bridges is not held to the total (reported).");
  prm.leave_subsection();
}

dem::WaterRule parse_water_rule(ParameterHandler &prm)
{
  prm.enter_subsection("Material");
  const std::string name = prm.get("water rule");
  const auto rule = name == "redistribute"  ? dem::WaterRule::redistribute
                  : name == "fixed share"   ? dem::WaterRule::fixed_share
                                            : dem::WaterRule::free_water;
  prm.leave_subsection();
  return rule;
}

dem::Material parse_dem_material(ParameterHandler &prm)
{
  prm.enter_subsection("Material");
  dem::Material m;
  m.density          = prm.get_double("density");
  m.normal_stiffness = prm.get_double("normal stiffness");
  const double zeta  = prm.get_double("damping ratio");
  m.damping_ratio    = zeta >= 0.0 ? zeta : dem::law::damping_ratio_from_restitution(prm.get_double("restitution coefficient"));
  m.friction         = prm.get_double("friction coefficient");
  m.tangential_law   = prm.get("tangential law") == "cundall-strack" ? dem::TangentialLaw::cundall_strack
                                                                      : dem::TangentialLaw::viscous_coulomb;
  m.tangential_stiffness = prm.get_double("tangential stiffness ratio") * m.normal_stiffness;
  m.tangential_viscosity = prm.get_double("tangential viscosity");
  m.surface_tension  = prm.get_double("surface tension");
  m.contact_angle    = prm.get_double("contact angle");
  m.water_density    = prm.get_double("water density");
  m.capillary        = false; // switched on by the water stage
  prm.leave_subsection();
  return m;
}

void declare_dem_numerics(ParameterHandler &prm)
{
  prm.enter_subsection("Numerics");
  declare(prm, "time step factor", "0.1", Double(1e-6),
                    "dt = factor * sqrt(m_min / k_n) [-]. Above 0.5 is refused unless 'force time step'.");
  declare(prm, "force time step", "false", Bool(), "Accept a time step factor above 0.5.");
  declare(prm, "verlet skin", "0.15", Double(0.0, 2.0),
                    "Verlet skin as a fraction of the mean diameter [-] (speed only, never accuracy).");
  declare(prm, "kinetic stress", "false", Bool(),
                    "Add the kinetic term -sum m v v / V (fluctuations) to the stress.");
  prm.leave_subsection();
}

void parse_dem_numerics(ParameterHandler &prm, dem::PeriodicCell &cell, dem::Program &program)
{
  prm.enter_subsection("Numerics");
  program.time_step_factor = prm.get_double("time step factor");
  program.force_time_step  = prm.get_bool("force time step");
  cell.skin_factor         = prm.get_double("verlet skin");
  cell.kinetic_stress      = prm.get_bool("kinetic stress");
  prm.leave_subsection();
  if (program.time_step_factor > 0.5 && !program.force_time_step)
    throw dem::InputError("subsection 'Numerics': time step factor = " + std::to_string(program.time_step_factor) +
                          " is above the stable limit 0.5; set 'force time step = true' to run anyway");
}

std::string pendular_warning(double w, const std::string &where)
{
  if (!(w > pendular_limit))
    return "";
  std::ostringstream os;
  os << where << " = " << w << " is above " << pendular_limit
     << ", the end of the pendular regime: bridges merge into funicular clusters there, which the "
        "pairwise capillary bridge law (Soulie, eq. 3) and its rupture distance (Lian, eq. 4) do not "
        "describe; the run goes on, but its capillary forces are an extrapolation";
  return os.str();
}

void declare_relax_criterion(ParameterHandler &prm)
{
  declare(prm, "unbalanced force tolerance", "0.01", Double(0.0),
                    "Equilibrium: mean |net force| / mean |contact force| at most this [-].");
  declare(prm, "stress tolerance", "0.001", Double(0.0),
                    "Equilibrium: largest |stress change| over one window at most this times "
                    "max(|p|, 1 Pa) [-].");
  declare(prm, "relax window", "200", Integer(1), "Steps over which the stress change is measured.");
  declare(prm, "relax check interval", "0", Integer(0),
          "Steps between two tests of the criterion: 0 once per window; a divisor of the window "
          "tests the change over the last whole window that often.");
  declare(prm, "maximum relax steps", "2000000", Integer(1),
                    "Relaxation gives up (and the summary says converged = false) after this many steps.");
}

dem::RelaxCriterion parse_relax_criterion(ParameterHandler &prm)
{
  dem::RelaxCriterion c;
  c.ufr_tolerance    = prm.get_double("unbalanced force tolerance");
  c.stress_tolerance = prm.get_double("stress tolerance");
  c.window           = prm.get_integer("relax window");
  c.check_interval   = prm.get_integer("relax check interval");
  c.max_steps        = prm.get_integer("maximum relax steps");
  dem::check_relax_criterion(c);
  return c;
}

void declare_packing(ParameterHandler &prm)
{
  prm.enter_subsection("Packing");
  declare(prm, "number of grains", "1000", Integer(2, 100000000), "Grains in the cell.");
  declare(prm, "size distribution", "uniform", Selection("uniform|uniform-volume|lognormal|list"),
                    "uniform: diameters uniform in [min, max]; uniform-volume: equal solid volume per "
                    "diameter interval (pdf ~ D^-3); lognormal: ln D normal, truncated to [min, max]; "
                    "list: diameters from 'diameter file'.");
  declare(prm, "minimum diameter", "0.001", Double(1e-300), "[m]");
  declare(prm, "maximum diameter", "0.002", Double(1e-300), "[m]");
  declare(prm, "median diameter", "0.0015", Double(1e-300), "lognormal: median [m].");
  declare(prm, "log standard deviation", "0.2", Double(0.0), "lognormal: sigma of ln D [-].");
  declare(prm, "diameter file", "", FileName(), "list: one diameter per line [m].");
  declare(prm, "seed", "1", Integer(0), "Random seed: the same seed gives the same packing.");
  declare(prm, "initial solid fraction", "0.3", Double(0.01, 0.45),
                    "Solid fraction of the random gas before compression [-].");
  declare(prm, "target pressure", "1000", Double(0.0),
                    "Isotropic compression to this mean stress [Pa] (compression positive).");
  declare(prm, "target solid fraction", "0", Double(0.0, 0.74),
                    "If > 0: compress to this solid fraction instead of a pressure [-].");
  declare(prm, "preparation friction", "0", Double(0.0),
                    "Grain friction during compression [-]: 0 gives the densest states.");
  declare(prm, "pressure tolerance", "0.01", Double(0.0, 1.0),
                    "Relative tolerance on stress targets of relaxation stages [-].");
  declare(prm, "maximum strain per step", "1e-4", Double(0.0, 0.01),
                    "Cap of the compression strain increment per time step [-].");
  declare(prm, "local damping", "0.2", Double(0.0, 0.99),
                    "Cundall non-viscous damping during preparation [-].");
  declare(prm, "cell file", "", FileName(),
                    "Start from a saved cell (exact state) instead of preparing one.");
  declare(prm, "sphere file", "", FileName(),
                    "Start from an 'x y z r' sphere list [m] (then compressed as above); a fifth number "
                    "on a line, 'x y z r rho', is that grain's density [kg/m^3].");
  declare_relax_criterion(prm);
  prm.leave_subsection();
}

dem::Stage parse_packing(ParameterHandler &prm)
{
  prm.enter_subsection("Packing");
  dem::Stage s;
  s.kind  = dem::StageKind::prepare;
  s.label = "prepare";
  dem::PrepareSpec &p = s.prepare;
  p.n_grains = prm.get_integer("number of grains");
  const std::string dist = prm.get("size distribution");
  p.sizes.kind = dist == "uniform"          ? dem::SizeDistribution::uniform
               : dist == "uniform-volume"   ? dem::SizeDistribution::uniform_volume
               : dist == "lognormal"        ? dem::SizeDistribution::lognormal
                                            : dem::SizeDistribution::list;
  p.sizes.d_min     = prm.get_double("minimum diameter");
  p.sizes.d_max     = prm.get_double("maximum diameter");
  p.sizes.median    = prm.get_double("median diameter");
  p.sizes.sigma     = prm.get_double("log standard deviation");
  p.sizes.list_file = prm.get("diameter file");
  p.seed            = prm.get_integer("seed");
  p.initial_solid_fraction = prm.get_double("initial solid fraction");
  p.target_pressure        = prm.get_double("target pressure");
  p.target_solid_fraction  = prm.get_double("target solid fraction");
  p.friction               = prm.get_double("preparation friction");
  p.pressure_tolerance     = prm.get_double("pressure tolerance");
  p.max_strain_per_step    = prm.get_double("maximum strain per step");
  p.cell_file              = prm.get("cell file");
  p.sphere_file            = prm.get("sphere file");
  s.local_damping          = prm.get_double("local damping");
  s.relax                  = parse_relax_criterion(prm);
  if (p.sizes.kind != dem::SizeDistribution::list && p.sizes.d_min > p.sizes.d_max)
    throw dem::InputError("subsection 'Packing': minimum diameter = " + std::to_string(p.sizes.d_min) +
                          " m exceeds maximum diameter = " + std::to_string(p.sizes.d_max) + " m");
  if (p.target_solid_fraction == 0.0 && !(p.target_pressure > 0.0) && p.cell_file.empty())
    throw dem::InputError("subsection 'Packing': give a target pressure > 0 Pa or a target solid fraction > 0");
  prm.leave_subsection();
  return s;
}
} // namespace meniscus::app
