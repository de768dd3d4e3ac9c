// `meniscus shear-box FILE.prm`: the wall-bounded direct shear test of the seed paper (section
// 3.1): deposition under gravity (or a saved sample), dead-weight normal stress, wetting by the
// global water rule, shearing of the upper half at constant velocity.
#include <deal.II/base/parameter_handler.h>

#include <chrono>
#include <cmath>
#include <iostream>

#include "coupling/app/command.h"
#include "coupling/app/dem_parameters.h"
#include "coupling/app/output.h"
#include "dem/shear_box.h"

namespace meniscus::app
{
namespace
{
using dealii::ParameterHandler;
using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::FileName;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;

void declare_box(ParameterHandler &prm)
{
  declare_output_directory(prm, "results/shear_box");
  declare(prm, "output interval", "200", Integer(1),
          "Time steps per row of history.csv; each row holds the mean of tau over those steps.");
  declare(prm, "progress", "true", Bool(), "Progress line on stderr.");
  declare_dem_material(prm);
  prm.enter_subsection("Shear box");
  declare(prm, "number of grains", "7307", Integer(10, 10000000),
          "Grains in the sample (the paper's simulation has 7307).");
  declare(prm, "minimum diameter", "0.0008", Double(1e-300),
          "Diameters are uniform (number-weighted) in [minimum, maximum] [m]. [0.8, 2.5] mm gives "
          "<D> = 1.65 mm and s = <D>^3/<D^3> = 0.79, the paper's sample.");
  declare(prm, "maximum diameter", "0.0025", Double(1e-300), "[m]");
  declare(prm, "seed", "1", Integer(0), "Random seed of the sizes and of the gas.");
  declare(prm, "box length", "0.04", Double(1e-300),
          "Length of the box along the shear direction x; the shear plane area is S = length x width [m].");
  declare(prm, "box width", "0.04", Double(1e-300),
          "Period along y (out of plane: periodic, see dem/shear_box.h for why) [m]; at least 3 "
          "times the largest diameter plus the bridge range.");
  declare(prm, "nominal solid fraction", "0.6", Double(0.3, 0.74),
          "Sets the nominal box height H = V_solid / (phi L W) reported with the results [-].");
  declare(prm, "wall friction", "0.3", Double(0.0), "Coulomb coefficient of grain-wall contacts [-].");
  declare(prm, "wall bridges", "false", Bool(),
          "Capillary bridges between grains and walls (Soulie law with R1 = R2 = the grain radius).");
  declare(prm, "wetting", "contacts", Selection("contacts|rupture distance"),
          "Pairs that receive a bridge at wetting: the contacts (the seed paper), or also every grain "
          "pair within the rupture distance of the bridge it would get (dem::WettingReach; an "
          "exploration of the largest number of bonds the water can hold).");
  declare(prm, "preparation friction", "0.3", Double(0.0),
          "Grain and wall friction while depositing [-]: lower gives denser samples.");
  declare(prm, "preparation stress", "100", Double(0.0), "Plate stress during deposition [Pa].");
  declare(prm, "preparation damping", "0.2", Double(0.0, 0.99),
          "Cundall local damping during deposition only [-] (not physical; 0 while shearing).");
  declare(prm, "normal stress", "300", Double(1e-300),
          "sigma_n on the shear plane, compression positive: (plate dead weight + weight of the "
          "grains above the plane) / S [Pa]. Must exceed the grains' own contribution.");
  declare(prm, "shear velocity", "0.0049", Double(1e-300), "Velocity of the upper half [m/s].");
  declare(prm, "travel", "0.003", Double(1e-300), "Horizontal displacement at the end of the test [m].");
  declare(prm, "residual window start", "0.5", Double(0.0, 0.99),
          "The residual shear stress is the mean of tau over displacements from this fraction of "
          "the travel to its end [-].");
  declare(prm, "shear zone half thickness", "0.004", Double(1e-300),
          "Half thickness of the slab about the shear plane where z, phi, kappa are also measured [m].");
  declare(prm, "sample file", "", FileName(),
          "Start from a sample saved by 'save sample' (skips the deposition).");
  declare(prm, "save sample", "", FileName(), "Save the prepared (dry, deposited) sample here.");
  declare(prm, "save sheared sample", "", FileName(),
          "Save the sample at the end of shearing here (grains and box state, the format of `save sample`).");
  declare(prm, "time step factor", "0.3", Double(1e-6, 0.5), "dt = factor sqrt(m_min/k_n) [-].");
  declare(prm, "verlet skin", "0.15", Double(0.01, 2.0), "Verlet skin / <D> [-] (speed only).");
  declare(prm, "relax tolerance", "0.02", Double(0.0),
          "Before shearing, relax (after loading and after wetting) until the unbalanced force "
          "ratio is below this [-].");
  declare(prm, "maximum relax steps", "10000", Integer(1), "Per relaxation [steps].");
  prm.leave_subsection();
}

io::Json micro_json(const dem::BoxMicro &m)
{
  io::Json j;
  j.set("n_grains", static_cast<long>(m.n_grains));
  j.set("D_mean_m", m.d_mean);
  j.set("s_polydispersity", m.s);
  j.set("solid_fraction", m.solid_fraction);
  j.set("coordination", m.coordination);
  j.set("liquid_bonds_per_grain_z", m.z);
  j.set("kappa_N_per_m", m.kappa);
  j.set("bond_force_fraction", m.bond_force_fraction);
  j.set("bonds_in_contact", m.bonds_in_contact);
  j.set("c_th_over_tan_phi_Pa", m.c_th_over_tan_phi);
  return j;
}

int run(ParameterHandler &prm, const RunContext &)
{
  const auto t0 = std::chrono::steady_clock::now();
  const std::string dir = prepare_output_directory(prm.get("output directory"));
  dem::ShearTestSpec s;
  s.material = parse_dem_material(prm);
  s.water_rule = parse_water_rule(prm);
  prm.enter_subsection("Material");
  s.water_content = prm.get_double("water content");
  prm.leave_subsection();
  prm.enter_subsection("Shear box");
  s.n_grains = prm.get_integer("number of grains");
  s.sizes.kind  = dem::SizeDistribution::uniform;
  s.sizes.d_min = prm.get_double("minimum diameter");
  s.sizes.d_max = prm.get_double("maximum diameter");
  if (s.sizes.d_min > s.sizes.d_max)
    throw dem::InputError("subsection 'Shear box': minimum diameter = " + std::to_string(s.sizes.d_min) +
                          " m exceeds maximum diameter = " + std::to_string(s.sizes.d_max) + " m");
  s.seed   = prm.get_integer("seed");
  s.length = prm.get_double("box length");
  s.width  = prm.get_double("box width");
  s.nominal_solid_fraction = prm.get_double("nominal solid fraction");
  s.wall_friction = prm.get_double("wall friction");
  s.wall_bridges  = prm.get_bool("wall bridges");
  s.wetting = prm.get("wetting") == "contacts" ? dem::WettingReach::contacts : dem::WettingReach::rupture_distance;
  s.preparation_friction = prm.get_double("preparation friction");
  s.preparation_stress   = prm.get_double("preparation stress");
  s.preparation_damping  = prm.get_double("preparation damping");
  s.normal_stress  = prm.get_double("normal stress");
  s.shear_velocity = prm.get_double("shear velocity");
  s.travel         = prm.get_double("travel");
  s.residual_from  = prm.get_double("residual window start");
  s.zone_half_thickness = prm.get_double("shear zone half thickness");
  s.sample_in  = prm.get("sample file");
  s.sample_out = prm.get("save sample");
  s.sheared_sample_out = prm.get("save sheared sample");
  s.time_step_factor = prm.get_double("time step factor");
  s.skin_factor      = prm.get_double("verlet skin");
  s.relax_ufr        = prm.get_double("relax tolerance");
  s.max_relax_steps  = prm.get_integer("maximum relax steps");
  prm.leave_subsection();
  s.history_csv     = dir + "/history.csv";
  s.output_interval = prm.get_integer("output interval");
  s.progress        = prm.get_bool("progress");
  if (s.water_content > 0.05)
    std::cerr << "meniscus: warning: water content " << s.water_content
              << " is above ~0.05, beyond the pendular regime the bridge law assumes\n";

  const dem::ShearTestResult r = dem::run_shear_test(s);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  io::Json res;
  res.set("stress_convention", "tau, sigma_n, c compression/resistance positive (soil mechanics)");
  res.set("water_content", s.water_content);
  res.set("normal_stress_target_Pa", s.normal_stress);
  res.set("normal_stress_Pa", r.normal_stress);
  res.set("normal_stress_on_plane_Pa", r.normal_stress_on_plane);
  res.set("plate_stress_Pa", r.plate_stress);
  res.set("residual_shear_stress_Pa", r.residual_shear_stress);
  res.set("residual_shear_stress_std_Pa", r.residual_shear_stress_std);
  res.set("residual_shear_stress_lower_Pa", r.residual_shear_stress_lower);
  res.set("residual_window", "displacement from " + std::to_string(s.residual_from) + " x travel to travel");
  res.set("peak_shear_stress_Pa", r.peak_shear_stress);
  res.set("plate_rise_m", r.plate_rise);
  res.set("box_length_m", s.length);
  res.set("box_width_m", s.width);
  res.set("box_height_nominal_m", r.box_height_nominal);
  res.set("sample_height_m", r.sample_height);
  res.set("shear_plane_height_m", r.split);
  res.set("box_solid_fraction", r.box_solid_fraction);
  res.set("inertial_number", r.inertial_number);
  res.set("stiffness_number", r.stiffness_number);
  res.set("time_step_s", r.time_step);
  res.set("steps", static_cast<long>(r.steps));
  res.set("shear_steps", static_cast<long>(r.shear_steps));
  res.set("preparation_wall_s", r.preparation_wall_s);
  res.set("sample_at_wetting", micro_json(r.sample_at_wetting));
  res.set("sample", micro_json(r.sample_end));
  res.set("shear_zone", micro_json(r.zone_end));
  io::Json water;
  water.set("total_m3", r.water.total);
  water.set("free_m3", r.water.free);
  water.set("bridges_formed", static_cast<long>(r.water.formed));
  water.set("bridges_ruptured", static_cast<long>(r.water.ruptured));
  res.set("water", water);
  write_summary(dir, "shear-box", prm, wall, res);
  std::cout << "shear-box: w = " << s.water_content << ", sigma_n = " << r.normal_stress
            << " Pa, residual tau = " << r.residual_shear_stress << " Pa (+- " << r.residual_shear_stress_std
            << "), z = " << r.sample_end.z << ", " << wall << " s\nresults in " << dir
            << "/ (history.csv, summary.json)\n";
  return 0;
}
} // namespace

Command shear_box_command()
{
  return {"shear-box", "wall-bounded direct shear box: deposition, normal stress, wetting, shearing",
          declare_box, nullptr, run};
}
} // namespace meniscus::app
