#include "dem/program.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include "dem/vtk.h"

namespace meniscus::dem
{
namespace
{
double wall_now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
} // namespace

std::vector<std::string> history_columns()
{
  return {"stage [-]",          "time [s]",
          "strain_xx [-]",      "strain_yy [-]",      "strain_zz [-]",
          "strain_yz [-]",      "strain_xz [-]",      "strain_xy [-]",
          "stress_xx [Pa]",     "stress_yy [Pa]",     "stress_zz [Pa]",
          "stress_yz [Pa]",     "stress_xz [Pa]",     "stress_xy [Pa]",
          "p [Pa]",             "q [Pa]",             "p_capillary [Pa]",
          "solid_fraction [-]", "coordination [-]",   "liquid_bonds_per_grain [-]",
          "n_bridges [-]",      "water_in_bridges [m3]", "free_water [m3]",
          "kinetic_energy [J]", "unbalanced_force_ratio [-]", "inertial_number [-]",
          "sliding_fraction [-]"};
}

void run_preparation(PeriodicCell &cell, const PrepareSpec &spec, double local_damping, const RelaxCriterion &relax)
{
  Program prog;
  prog.progress = false;
  Stage s;
  s.kind          = StageKind::prepare;
  s.prepare       = spec;
  s.local_damping = local_damping;
  s.relax         = relax;
  prog.stages.push_back(s);
  ProgramRunner(cell, prog).run();
}

bool network_spans_cell(const PeriodicCell &cell)
{
  // Breadth-first search over the graph of interacting pairs, giving every grain the lattice
  // offset of the image reached from its cluster's root. Meeting a grain again at another
  // offset closes a loop around the periodic cell.
  const std::size_t n = cell.grains.size();
  std::vector<std::vector<std::pair<int, Eigen::Vector3i>>> next(n);
  for (const Pair &P : cell.pairs())
    {
      const bool linked = (P.state & Pair::in_contact) || (P.state & Pair::has_bridge);
      if (!linked)
        continue;
      const Eigen::Vector3i s(P.shift / 9 - 1, (P.shift / 3) % 3 - 1, P.shift % 3 - 1);
      next[P.i].emplace_back(P.j, s);
      next[P.j].emplace_back(P.i, -s);
    }
  std::vector<char> seen(n, 0);
  std::vector<Eigen::Vector3i> offset(n, Eigen::Vector3i::Zero());
  std::vector<int> queue;
  for (std::size_t root = 0; root < n; ++root)
    {
      if (seen[root])
        continue;
      seen[root] = 1;
      queue.assign(1, static_cast<int>(root));
      for (std::size_t q = 0; q < queue.size(); ++q)
        {
          const int i = queue[q];
          for (const auto &[j, s] : next[i])
            {
              const Eigen::Vector3i o = offset[i] + s;
              if (!seen[j])
                {
                  seen[j]   = 1;
                  offset[j] = o;
                  queue.push_back(j);
                }
              else if (offset[j] != o)
                return true;
            }
        }
    }
  return false;
}

std::vector<Mat3> read_increments(const std::string &path)
{
  std::ifstream is(path);
  if (!is)
    throw InputError("strain path file '" + path + "' cannot be opened");
  return read_increments(is, path);
}

std::vector<Mat3> read_increments(std::istream &is, const std::string &path)
{
  std::vector<Mat3> out;
  std::string line;
  int lineno = 0;
  while (std::getline(is, line))
    {
      ++lineno;
      const auto hash = line.find('#');
      if (hash != std::string::npos)
        line.resize(hash);
      std::replace(line.begin(), line.end(), ',', ' ');
      std::istringstream ls(line);
      std::vector<double> v;
      std::string tok;
      bool numeric = true;
      while (ls >> tok)
        {
          try
            {
              std::size_t used;
              v.push_back(std::stod(tok, &used));
              numeric &= used == tok.size() && std::isfinite(v.back());
            }
          catch (const std::exception &)
            {
              numeric = false;
            }
        }
      if (v.empty() && numeric)
        continue;
      if (!numeric)
        {
          if (out.empty() && lineno == 1)
            continue; // header line
          throw InputError("strain path file '" + path + "', line " + std::to_string(lineno) +
                           ": not a row of 9 finite numbers");
        }
      if (v.size() != 9)
        throw InputError("strain path file '" + path + "', line " + std::to_string(lineno) + ": " +
                         std::to_string(v.size()) + " numbers, expected 9 (xx xy xz yx yy yz zx zy zz)");
      Mat3 m;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          m(a, b) = v[3 * a + b];
      // The step count of an increment is |H| / (rate dt): an absurd component (a typo, a
      // unit error) would run for ever instead of failing. 1 is a 100 % strain in one row.
      if (!(m.cwiseAbs().maxCoeff() <= 1.0))
        throw InputError("strain path file '" + path + "', line " + std::to_string(lineno) +
                         ": increment component " + std::to_string(m.cwiseAbs().maxCoeff()) +
                         " is not allowed (|component| <= 1 per row; split larger increments)");
      out.push_back(m);
    }
  if (out.empty())
    throw InputError("strain path file '" + path + "' holds no increment");
  return out;
}

ProgramRunner::ProgramRunner(PeriodicCell &cell, const Program &program)
  : cell_(cell), program_(program), progress_("rve", program.progress)
{
  if (!program.output_directory.empty())
    history_ = io::CsvSeries(program.output_directory + "/history.csv", history_columns());
}

void ProgramRunner::record()
{
  const Grains &g = cell_.grains;
  const double  n = static_cast<double>(g.size());
  const Mat3    s = cell_.stress();
  const Mat3   &e = cell_.strain;
  std::vector<double> row = {double(stage_index_), cell_.time,
                             e(0, 0), e(1, 1), e(2, 2), e(1, 2), e(0, 2), e(0, 1),
                             s(0, 0), s(1, 1), s(2, 2), s(1, 2), s(0, 2), s(0, 1),
                             mean_pressure(s), deviatoric_stress(s), mean_pressure(cell_.stress_capillary()),
                             cell_.solid_fraction(), 2.0 * cell_.n_contacts() / n, 2.0 * cell_.n_bridges() / n,
                             double(cell_.n_bridges()), cell_.water_in_bridges(), cell_.water.free,
                             cell_.kinetic_energy(), cell_.unbalanced_force_ratio(),
                             inertial_number(cell_, d_mean_),
                             cell_.n_contacts() ? double(cell_.n_sliding()) / cell_.n_contacts() : 0.0};
  history_.add_row(row);
  if (history_.n_rows() % 200 == 0)
    history_.flush();
}

void ProgramRunner::snapshot()
{
  if (program_.output_directory.empty())
    return;
  char name[64];
  std::snprintf(name, sizeof name, "/grains_%05ld.vtu", static_cast<long>(snapshots_));
  write_grains_vtu(cell_, program_.output_directory + name);
  std::snprintf(name, sizeof name, "/network_%05ld.vtu", static_cast<long>(snapshots_));
  write_network_vtu(cell_, program_.output_directory + name);
  ++snapshots_;
}

void ProgramRunner::steps(const Control &c, std::int64_t n, StageReport &r)
{
  const std::int64_t out = std::max<std::int64_t>(1, program_.output_interval);
  for (std::int64_t k = 0; k < n; ++k)
    {
      apply_control(cell_, c);
      if (check_energy_)
        work_ += cell_.volume() * (cell_.stress().cwiseProduct(0.5 * (cell_.L + cell_.L.transpose()))).sum() * cell_.dt;
      cell_.run(1);
      ++r.steps;
      ++done_steps_;
      if (cell_.step_count % out == 0)
        {
          // Checked before the row is recorded: a non-finite state never reaches history.csv.
          if (!std::isfinite(cell_.stress().norm()))
            throw RunError("the stress became NaN or infinite at step " + std::to_string(cell_.step_count) +
                           ": the time step is too large for these stiffnesses, or the cell blew up");
          if (check_energy_)
            {
              const double e = cell_.kinetic_energy() + cell_.elastic_energy();
              // Slack: 2x the budget plus 1e-3 of it per stage; the leapfrog error is < 1 %.
              if (e > 2.0 * (energy_0_ + std::max(work_, 0.0)) + 1e-12)
                throw RunError("energy check failed at step " + std::to_string(cell_.step_count) + ": kinetic + elastic energy " +
                               std::to_string(e) + " J exceeds twice the initial energy plus the work done (" +
                               std::to_string(energy_0_ + work_) + " J): the time step is unstable");
            }
          record();
          progress_.update(planned_steps_ > 0 ? std::min(1.0, double(done_steps_) / planned_steps_) : 0.0,
                           "stage " + std::to_string(stage_index_ + 1) + "/" + std::to_string(program_.stages.size()));
        }
      if (program_.snapshot_interval > 0 && cell_.step_count % program_.snapshot_interval == 0)
        snapshot();
    }
}

bool ProgramRunner::relax(const Stage &s, const Control &c, StageReport &r)
{
  const RelaxCriterion &rc = s.relax;
  RelaxMonitor monitor(rc, cell_.stress());
  while (monitor.running())
    {
      steps(c, monitor.interval(), r);
      const Mat3 now = cell_.stress();
      bool       ok  = monitor.sample(now, cell_.unbalanced_force_ratio());
      // Stress-driven components must also sit on their targets.
      for (int a = 0; a < 6 && ok; ++a)
        if (c.stress_driven[a])
          ok = std::abs(now(voigt_i[a], voigt_j[a]) - c.target_stress[a]) <=
               s.prepare.pressure_tolerance * std::max(std::abs(c.target_stress[a]), rc.p_floor);
      if (ok)
        return true;
    }
  return false;
}

void ProgramRunner::prepare(const Stage &s, StageReport &r)
{
  const PrepareSpec &ps = s.prepare;
  const double friction = cell_.material.friction;
  // A cell read from a file that is too thin for its own grains is bad input (exit code 2),
  // named with its file, not a failure of the run.
  auto initialize_from = [this](const std::string &what) {
    try
      {
        cell_.initialize();
      }
    catch (const RunError &e)
      {
        throw InputError(what + ": " + e.what());
      }
  };
  if (!ps.cell_file.empty())
    {
      cell_.load(ps.cell_file);
      initialize_from("cell file '" + ps.cell_file + "'");
      if (!program_.keep_saved_time_step)
        cell_.set_time_step_factor(program_.time_step_factor, program_.force_time_step);
      d_mean_ = mean_diameter(cell_.grains);
      return;
    }
  if (!ps.sphere_file.empty())
    read_sphere_list(cell_, ps.sphere_file, cell_.material.density);
  else
    {
      Random rng(ps.seed);
      const auto d = sample_diameters(ps.sizes, ps.n_grains, rng);
      make_gas(cell_, d, cell_.material.density, ps.initial_solid_fraction, rng);
    }
  cell_.set_time_step_factor(program_.time_step_factor, program_.force_time_step);
  if (!ps.sphere_file.empty())
    initialize_from("sphere list '" + ps.sphere_file + "'");
  else
    cell_.initialize();
  d_mean_ = mean_diameter(cell_.grains);
  cell_.material.friction = ps.friction;
  cell_.local_damping     = s.local_damping;
  Control c = s.control;
  c.max_rate = ps.max_strain_per_step / cell_.dt;
  if (ps.target_solid_fraction > 0.0)
    {
      // Strain-driven isotropic compression to the solid fraction, then relaxation at that volume.
      const double phi = cell_.solid_fraction();
      if (ps.target_solid_fraction > 0.74)
        throw InputError("target solid fraction = " + std::to_string(ps.target_solid_fraction) +
                         " cannot be packed with spheres (at most 0.74)");
      if (ps.target_solid_fraction > phi)
        {
          const double eps   = std::log(phi / ps.target_solid_fraction) / 3.0; // < 0 per axis
          const auto   n     = static_cast<std::int64_t>(std::ceil(-eps / ps.max_strain_per_step));
          Control      comp;
          comp.L = (eps / (n * cell_.dt)) * Mat3::Identity();
          planned_steps_ += n;
          steps(comp, n, r);
        }
      r.converged = relax(s, Control{}, r);
    }
  else
    {
      for (int a = 0; a < 3; ++a)
        {
          c.stress_driven[a] = true;
          c.target_stress[a] = -ps.target_pressure;
        }
      r.converged = relax(s, c, r);
    }
  cell_.grains.clear_motion();
  cell_.material.friction = friction;
}

void ProgramRunner::run_stage(const Stage &s, StageReport &r)
{
  if (s.friction >= 0.0)
    cell_.material.friction = s.friction;
  cell_.local_damping = s.local_damping;
  // Dry loading stages only: wet cells also convert capillary potential energy, untracked here.
  check_energy_ = s.kind != StageKind::prepare && s.kind != StageKind::water && !cell_.material.capillary &&
                  cell_.grains.size() > 0 && cell_.n_contacts() > 0;
  if (check_energy_)
    {
      energy_0_ = cell_.kinetic_energy() + cell_.elastic_energy();
      work_     = 0.0;
    }
  switch (s.kind)
    {
      case StageKind::prepare:
        prepare(s, r);
        break;
      case StageKind::relax:
        r.converged = relax(s, s.control, r);
        break;
      case StageKind::water:
        cell_.set_water_content(s.water_content);
        r.converged = relax(s, s.control, r);
        break;
      case StageKind::load:
        {
          // The driving component is the largest strain-driven rate; the stage ends when its
          // accumulated strain reaches strain_amount.
          double rate = 0.0;
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b)
              rate = std::max(rate, std::abs(s.control.L(a, b)));
          if (!(rate > 0.0))
            throw InputError("stage '" + s.label + "': a load stage needs a non-zero strain rate");
          const auto n = static_cast<std::int64_t>(std::llround(s.strain_amount / (rate * cell_.dt)));
          steps(s.control, n, r);
          break;
        }
      case StageKind::cyclic:
        {
          double position = 0.0;
          std::vector<double> targets;
          for (int k = 0; k < s.cycles; ++k)
            targets.insert(targets.end(), {s.amplitude, 0.0, -s.amplitude, 0.0});
          for (double target : targets)
            {
              const double dist = target - position;
              const auto   n    = static_cast<std::int64_t>(std::llround(std::abs(dist) / (s.rate * cell_.dt)));
              if (n == 0)
                continue;
              Control c = s.control;
              c.L(s.cyclic_i, s.cyclic_j) = dist / (n * cell_.dt);
              steps(c, n, r);
              position = target;
            }
          break;
        }
      case StageKind::path:
        for (const Mat3 &inc : s.increments)
          {
            const double big = inc.cwiseAbs().maxCoeff();
            const auto   n   = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(big / (s.rate * cell_.dt))));
            Control c = s.control;
            c.L = inc / (n * cell_.dt);
            steps(c, n, r);
          }
        break;
    }
}

std::vector<StageReport> ProgramRunner::run()
{
  std::vector<StageReport> reports;
  for (stage_index_ = 0; stage_index_ < static_cast<int>(program_.stages.size()); ++stage_index_)
    {
      const Stage &s = program_.stages[stage_index_];
      StageReport  r;
      r.label = s.label;
      const double t0 = wall_now();
      try
        {
          run_stage(s, r);
        }
      catch (const RunError &)
        {
          // The rows recorded so far are finite (checked before recording): keep them on disk
          // up to the failure, so that a failed run still shows how it got there.
          history_.flush();
          throw;
        }
      r.wall_s = wall_now() - t0;
      r.stress = cell_.stress();
      r.strain = cell_.strain;
      r.n_contacts   = cell_.n_contacts();
      r.n_bridges    = cell_.n_bridges();
      r.network_lost = !network_spans_cell(cell_);
      reports.push_back(r);
      if (!std::isfinite(cell_.stress().norm()))
        throw RunError("the stress became NaN or infinite in stage '" + s.label + "' (step " +
                       std::to_string(cell_.step_count) + "): the cell blew up");
      record();
      history_.flush();
    }
  progress_.finish();
  if (program_.snapshot_interval > 0)
    snapshot();
  return reports;
}

io::Json ProgramRunner::micromechanics() const
{
  const Grains &g = cell_.grains;
  const double  n = static_cast<double>(g.size());
  const double  d = mean_diameter(g);
  const double  s = polydispersity_factor(g);
  double kappa_sum = 0.0;
  std::int64_t nb = 0;
  for (std::size_t p = 0; p < cell_.bridges().size(); ++p)
    if (cell_.pairs()[p].state & Pair::has_bridge)
      {
        const Pair &P = cell_.pairs()[p];
        kappa_sum += law::capillary_kappa(cell_.bridges()[p].law, g.r[P.i], g.r[P.j]);
        ++nb;
      }
  const double z     = 2.0 * nb / n;
  const double kappa = nb ? kappa_sum / nb : 0.0;
  const double phi   = cell_.solid_fraction();
  io::Json j;
  j.set("n_grains", static_cast<long>(g.size()));
  j.set("D_mean_m", d);
  j.set("s_polydispersity", s);
  j.set("s_definition", "<D>^3/<D^3>");
  j.set("solid_fraction", phi);
  j.set("coordination", 2.0 * cell_.n_contacts() / n);
  j.set("liquid_bonds_per_grain_z", z);
  j.set("kappa_N_per_m", kappa);
  // eq. 5 without its macroscopic friction factor: c_th = tan(phi) * this
  const double c_th_over_tan_phi = 3.0 / (2.0 * law::pi) * kappa * s * phi * z / d;
  j.set("c_th_over_tan_phi_Pa", c_th_over_tan_phi);
  if (program_.macroscopic_friction > 0.0)
    {
      j.set("tan_phi", program_.macroscopic_friction);
      j.set("c_th_Pa", program_.macroscopic_friction * c_th_over_tan_phi);
    }
  j.set("water_content", cell_.water.content);
  return j;
}
} // namespace meniscus::dem
