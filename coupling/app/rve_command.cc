// `meniscus rve FILE.prm`: a periodic DEM cell driven through a loading program of stages.
#include <deal.II/base/parameter_handler.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <regex>

#include "coupling/app/command.h"
#include "coupling/app/dem_parameters.h"
#include "coupling/app/output.h"
#include "dem/program.h"
#include "dem/vtk.h"

namespace meniscus::app
{
namespace
{
using dealii::ParameterHandler;
using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::FileName;
using dealii::Patterns::Integer;
using dealii::Patterns::List;
using dealii::Patterns::Selection;

int n_stages_in_file = 1;

const char *component_names[6] = {"xx", "yy", "zz", "yz", "xz", "xy"};

void declare_stage(ParameterHandler &prm)
{
  declare(prm, "type", "load", Selection("relax|load|cyclic|path|water"),
                    "relax: hold the control until equilibrium; load: strain/stress-driven until "
                    "'strain amount'; cyclic: triangular cycles of one component; path: "
                    "increments from a CSV file; water: change the water content, then relax.");
  declare(prm, "label", "", dealii::Patterns::Anything(), "Name of the stage in outputs.");
  declare(prm, "velocity gradient", "0,0,0, 0,0,0, 0,0,0", List(Double(), 9, 9),
                    "Imposed velocity gradient L [1/s], row by row (xx,xy,xz, yx,yy,yz, zx,zy,zz); "
                    "v_x = L_xy y is simple shear in x along y. Its skew part is the spin. "
                    "Components chosen as stress-driven below are overridden by the servo.");
  for (const char *c : component_names)
    {
      declare(prm, std::string("control ") + c, "strain", Selection("strain|stress"),
                        std::string("Component ") + c + " of the strain rate: 'strain' follows the "
                        "velocity gradient, 'stress' is servo-controlled to 'stress " + c + "'.");
      declare(prm, std::string("stress ") + c, "0", Double(),
                        std::string("Target stress ") + c + " [Pa], compression positive (soil mechanics).");
    }
  declare(prm, "servo gain", "0.2", Double(0.0, 1.0),
                    "Fraction of the stress error corrected per step, through the affine "
                    "normal-contact stiffness of the packing [-]. 0.1-0.3 is stable.");
  declare(prm, "maximum servo rate", "1", Double(0.0),
                    "Cap on the strain rate of stress-driven components [1/s].");
  declare(prm, "strain amount", "0.1", Double(0.0),
                    "load: the stage ends when the largest strain-driven component has "
                    "accumulated this strain [-].");
  declare(prm, "cyclic component", "xy", Selection("xx|xy|xz|yx|yy|yz|zx|zy|zz"),
                    "cyclic: component of the velocity gradient that is cycled.");
  declare(prm, "amplitude", "0.01", Double(0.0), "cyclic: strain amplitude [-].");
  declare(prm, "cycles", "1", Integer(1), "cyclic: number of cycles (0 -> +a -> 0 -> -a -> 0).");
  declare(prm, "rate", "1", Double(0.0),
                    "cyclic and path: strain rate of the driven component [1/s].");
  declare(prm, "path file", "", FileName(),
                    "path: CSV of displacement-gradient increments, 9 numbers per row "
                    "(xx xy xz yx yy yz zx zy zz) [-].");
  declare(prm, "water content", "0.01", Double(0.0, 1.0),
                    "water: new water content w = m_water/m_grains [-]. The pendular regime ends "
                    "at 0.05 (a warning is printed above it).");
  declare(prm, "friction", "-1", Double(-1.0),
                    "Grain friction coefficient from this stage on [-]; -1 keeps the current one.");
  declare(prm, "local damping", "0", Double(0.0, 0.99),
                    "Cundall non-viscous damping during the stage [-]. Not physical: use in relax "
                    "or water stages only; 0 while loading.");
  declare_relax_criterion(prm);
}

// Warnings of the run (stderr as they arise, and summary.json).
std::vector<std::string> run_warnings;

void warn(const std::string &message)
{
  if (message.empty())
    return;
  std::cerr << "meniscus: warning: " << message << '\n';
  run_warnings.push_back(message);
}

dem::Stage parse_stage(ParameterHandler &prm, int index)
{
  dem::Stage s;
  const std::string type = prm.get("type");
  s.kind = type == "relax" ? dem::StageKind::relax
         : type == "load"  ? dem::StageKind::load
         : type == "cyclic" ? dem::StageKind::cyclic
         : type == "path"  ? dem::StageKind::path
                           : dem::StageKind::water;
  s.label = prm.get("label").empty() ? type + " " + std::to_string(index) : prm.get("label");
  const auto L = dealii::Utilities::string_to_double(
    dealii::Utilities::split_string_list(prm.get("velocity gradient")));
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      s.control.L(a, b) = L[3 * a + b];
  for (int k = 0; k < 6; ++k)
    {
      s.control.stress_driven[k] = prm.get(std::string("control ") + component_names[k]) == "stress";
      s.control.target_stress[k] = -prm.get_double(std::string("stress ") + component_names[k]);
    }
  s.control.gain     = prm.get_double("servo gain");
  s.control.max_rate = prm.get_double("maximum servo rate");
  s.strain_amount    = prm.get_double("strain amount");
  const std::string comp = prm.get("cyclic component");
  s.cyclic_i  = comp[0] - 'x';
  s.cyclic_j  = comp[1] - 'x';
  s.amplitude = prm.get_double("amplitude");
  s.cycles    = prm.get_integer("cycles");
  s.rate      = prm.get_double("rate");
  s.water_content = prm.get_double("water content");
  s.friction      = prm.get_double("friction");
  s.local_damping = prm.get_double("local damping");
  s.relax         = parse_relax_criterion(prm);
  const std::string where = "Stage " + std::to_string(index);
  if ((s.kind == dem::StageKind::cyclic || s.kind == dem::StageKind::path) && !(s.rate > 0.0))
    throw dem::InputError("subsection '" + where + "': rate = 0 is not allowed for a " + type + " stage (must be > 0 1/s)");
  if (s.kind == dem::StageKind::path)
    {
      if (prm.get("path file").empty())
        throw dem::InputError("subsection '" + where + "': a path stage needs 'path file'");
      s.increments = dem::read_increments(prm.get("path file"));
    }
  // Refused here rather than when the stage starts: a bad stage must not cost the outputs
  // (history.csv) of an earlier run in the same directory.
  if (s.kind == dem::StageKind::load && !(s.control.L.cwiseAbs().maxCoeff() > 0.0))
    throw dem::InputError("subsection '" + where + "': velocity gradient = 0 is not allowed for a load stage "
                          "(it needs a non-zero strain rate, 1/s)");
  if (s.kind == dem::StageKind::load && !(s.strain_amount > 0.0))
    throw dem::InputError("subsection '" + where + "': strain amount = 0 is not allowed for a load stage (must be > 0)");
  if (s.kind == dem::StageKind::water)
    warn(pendular_warning(s.water_content, "subsection '" + where + "', water content"));
  return s;
}

void declare_rve(ParameterHandler &prm)
{
  declare_output_directory(prm, "results/rve");
  declare(prm, "output interval", "500", Integer(1),
                    "Time steps between two rows of history.csv.");
  declare(prm, "snapshot interval", "0", Integer(0),
                    "Time steps between VTU snapshots of grains and network (0: final state only "
                    "if 'write snapshots' is true).");
  declare(prm, "write snapshots", "false", Bool(), "Write grains_*.vtu and network_*.vtu.");
  declare(prm, "save final cell", "true", Bool(),
                    "Write final.cell (exact state, continue with 'cell file') and final_spheres.txt (x y z r).");
  declare(prm, "progress", "true", Bool(), "Progress line with percentage and ETA on stderr.");
  declare(prm, "macroscopic friction coefficient", "0", Double(0.0),
                    "tan(phi) of the material's yield locus (e.g. from a shear campaign), the factor that "
                    "eq. 5 of the seed paper needs beyond the cell's own measures [-]: > 0 adds "
                    "c_th_Pa = tan(phi) (3/(2 pi)) kappa s phi z / <D> to summary.json's micromechanics "
                    "(c_th_over_tan_phi_Pa is always there); 0: not reported.");
  declare_dem_material(prm);
  declare_dem_numerics(prm);
  prm.enter_subsection("Numerics");
  declare(prm, "keep saved time step", "true", Bool(),
          "With a Packing 'cell file': true keeps the time step the cell was saved with (the run then "
          "continues the saved one bit for bit, and 'time step factor' is not used); false sets "
          "dt = time step factor * sqrt(m_min / k_n) for the loaded cell. A prepared packing always "
          "uses the factor.");
  prm.leave_subsection();
  declare_packing(prm);
  declare(prm, "number of stages", "1", Integer(0, 100),
                    "How many 'Stage N' subsections follow the preparation (Packing).");
  for (int k = 1; k <= n_stages_in_file; ++k)
    {
      prm.enter_subsection("Stage " + std::to_string(k));
      declare_stage(prm);
      prm.leave_subsection();
    }
}

// The number of stages decides which subsections exist: read it first, tolerantly.
void pre_parse(const std::string &file)
{
  ParameterHandler first;
  first.declare_entry("number of stages", "1", Integer(0, 100), "");
  first.parse_input(file, "", true);
  n_stages_in_file = std::max<long>(1, first.get_integer("number of stages"));
}

int run(ParameterHandler &prm, const RunContext &)
{
  const auto t0 = std::chrono::steady_clock::now();
  const std::string dir = prepare_output_directory(prm.get("output directory"));
  dem::PeriodicCell cell;
  dem::Program      program;
  cell.material = parse_dem_material(prm);
  cell.water.rule = parse_water_rule(prm);
  parse_dem_numerics(prm, cell, program);
  prm.enter_subsection("Numerics");
  program.keep_saved_time_step = prm.get_bool("keep saved time step");
  prm.leave_subsection();
  program.output_directory  = dir;
  program.output_interval   = prm.get_integer("output interval");
  program.snapshot_interval = prm.get_bool("write snapshots") ? prm.get_integer("snapshot interval") : 0;
  program.progress          = prm.get_bool("progress");
  program.macroscopic_friction = prm.get_double("macroscopic friction coefficient");
  program.stages.push_back(parse_packing(prm));
  prm.enter_subsection("Material");
  const double w0 = prm.get_double("water content");
  prm.leave_subsection();
  run_warnings.clear();
  warn(pendular_warning(w0, "subsection 'Material', water content"));
  if (w0 > 0.0)
    {
      // Wetting right after preparation, relaxed at the preparation pressure.
      dem::Stage wet;
      wet.kind          = dem::StageKind::water;
      wet.label         = "wet";
      wet.water_content = w0;
      wet.relax         = program.stages.front().relax;
      wet.local_damping = program.stages.front().local_damping;
      for (int a = 0; a < 3; ++a)
        {
          wet.control.stress_driven[a] = true;
          wet.control.target_stress[a] = -program.stages.front().prepare.target_pressure;
        }
      if (program.stages.front().prepare.target_solid_fraction > 0.0)
        wet.control = dem::Control{};
      wet.control.max_rate = 1.0;
      program.stages.push_back(wet);
    }
  const int n = prm.get_integer("number of stages");
  for (int k = 1; k <= n; ++k)
    {
      prm.enter_subsection("Stage " + std::to_string(k));
      program.stages.push_back(parse_stage(prm, k));
      prm.leave_subsection();
    }

  dem::ProgramRunner runner(cell, program);
  const auto reports = runner.run();
  if (prm.get_bool("save final cell"))
    {
      cell.save(dir + "/final.cell");
      dem::write_sphere_list(cell, dir + "/final_spheres.txt");
    }
  if (prm.get_bool("write snapshots") && program.snapshot_interval == 0)
    {
      dem::write_grains_vtu(cell, dir + "/grains_final.vtu");
      dem::write_network_vtu(cell, dir + "/network_final.vtu");
    }

  io::Json results;
  std::vector<io::Json> stages;
  std::int64_t total_steps = 0;
  for (const auto &r : reports)
    {
      io::Json s;
      s.set("label", r.label);
      s.set("steps", static_cast<long>(r.steps));
      s.set("wall_s", r.wall_s);
      s.set("converged", r.converged);
      s.set("p_Pa", dem::mean_pressure(r.stress));
      s.set("q_Pa", dem::deviatoric_stress(r.stress));
      s.set("stress_Pa_tension_positive", std::vector<double>(r.stress.data(), r.stress.data() + 9));
      s.set("strain", std::vector<double>(r.strain.data(), r.strain.data() + 9));
      s.set("n_contacts", static_cast<long>(r.n_contacts));
      s.set("n_bridges", static_cast<long>(r.n_bridges));
      s.set("network_lost", r.network_lost);
      stages.push_back(s);
      if (r.network_lost)
        warn("stage '" + r.label + "' ended with no network of contacts and bridges spanning the cell (" +
             std::to_string(r.n_contacts) + " contacts, " + std::to_string(r.n_bridges) +
             " bridges left in separate clusters): it carries no macroscopic stress and has no stiffness");
      total_steps += r.steps;
    }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  results.set("stages", stages);
  results.set("micromechanics", runner.micromechanics());
  results.set("time_steps", static_cast<long>(total_steps));
  results.set("time_step_s", cell.dt);
  results.set("particle_steps_per_s",
              wall > 0 ? double(total_steps) * cell.grains.size() / wall : 0.0);
  results.set("stress_convention", "stress_* tension positive; p, q, c compression positive");
  io::Json water;
  water.set("total_m3", cell.water.total);
  water.set("in_bridges_m3", cell.water_in_bridges());
  water.set("free_m3", cell.water.free);
  water.set("bridges_formed", static_cast<long>(cell.water.formed));
  water.set("bridges_ruptured", static_cast<long>(cell.water.ruptured));
  results.set("water", water);
  std::vector<io::Json> warnings;
  for (const auto &w : run_warnings)
    {
      io::Json j;
      j.set("message", w);
      warnings.push_back(j);
    }
  results.set("warnings", warnings);
  write_summary(dir, "rve", prm, wall, results);
  std::cout << "rve: " << program.stages.size() << " stages, " << total_steps << " time steps, "
            << cell.grains.size() << " grains, " << wall << " s\n"
            << "results in " << dir << "/ (history.csv, summary.json"
            << (prm.get_bool("save final cell") ? ", final.cell, final_spheres.txt" : "") << ")\n";
  return 0;
}
} // namespace

Command rve_command()
{
  return {"rve", "periodic DEM cell (RVE) test: preparation, then a loading program of stages",
          declare_rve, pre_parse, run};
}
} // namespace meniscus::app
