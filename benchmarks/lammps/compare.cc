// Meniscus against LAMMPS on the DEM issue's dry throughput scene, on this machine, in one run.
//
// The scene (benchmarks/throughput_scene.h): N spheres, diameters uniform in [1, 2] mm,
// 2600 kg/m^3, jammed without friction at p = 1 kPa, then mu = 0.4; k_n = 1e4 N/m, e = 0.5,
// dt = 0.1 sqrt(m_min/k_n), Cundall-Strack spring k_t = 2/7 k_n; simple shear L_xy = 1 1/s at
// constant volume; 10000 timed steps after 2000 of warm-up. The same prepared packing is written
// as a LAMMPS data file and run by LAMMPS's pair gran/hooke/history (benchmarks/lammps/scene.in),
// the classic granular pair style of the DEM codes most users know: the same spring-dashpot
// normal law, the same history spring with its Coulomb cap, the same neighbour skin and time
// step, and nve/sphere (velocity Verlet). Two differences, both documented in the JSON:
//   - LAMMPS's dashpot is m_eff gamma_n v_n with one gamma_n for every pair; it is set to the
//     value that gives e = 0.5 for two grains of the mean mass (Meniscus gives e = 0.5 to every
//     pair). Which pairs touch, hence the work per step, is the same to within the packing's
//     evolution (the contacts per grain of both runs are printed). Both clamp the normal force
//     at zero (LAMMPS's limit_damping).
//   - Debian builds LAMMPS for generic x86-64 (SSE2); Meniscus is built with -march=native.
//     That is what a user of either gets from Debian: the comparison is of what runs here.
// Timing: wall time of the 10000 timed steps for both (LAMMPS's 'Loop time'; it has no
// process-time figure), in rounds that run each code once per size in alternating order, so
// that the ratio is one within a round. Run it on an otherwise idle machine.
// Usage: bench_lammps_compare OUT.json [sizes...]   (default 1000 8000; LAMMPS binary: $LMP or
// 'lmp' on the PATH, Debian package lammps)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "benchmarks/output_argument.h"
#include "benchmarks/throughput_scene.h"
#include "benchmarks/timing.h"
#include "dem/io.h"
#include "dem/program.h"

using namespace meniscus;
using namespace meniscus::dem;

namespace
{
constexpr int timed_steps = 10000, rounds = 5;

struct LammpsRun
{
  double loop_s = 0.0, pressure = 0.0, contacts_per_grain = 0.0;
  std::vector<std::pair<std::string, double>> shares; ///< %total of Pair, Neigh, Comm, ...
};

struct MeniscusRun
{
  double wall_s = 0.0, cpu_s = 0.0, pressure = 0.0, contacts_per_grain = 0.0;
};

/// The prepared packing as a LAMMPS data file (atom style sphere, SI units). The cell must be
/// upper triangular, as LAMMPS's restricted triclinic box is (the prepared cube is diagonal).
void write_data_file(const PeriodicCell &c, const std::string &path)
{
  const Mat3 &h = c.h;
  if (h(1, 0) != 0.0 || h(2, 0) != 0.0 || h(2, 1) != 0.0)
    throw RunError("the prepared cell is not upper triangular; LAMMPS's box cannot hold it");
  const Mat3 h_inv = h.inverse();
  // The fluctuations plus the affine field of the shear that starts with the run (v_x = y);
  // the spins about the cell's (omega_z = -1/2 for L_xy = 1).
  std::ostringstream os;
  os.precision(17);
  os << "Meniscus throughput scene, " << c.grains.size() << " grains (bench_lammps_compare)\n\n"
     << c.grains.size() << " atoms\n1 atom types\n\n"
     << "0 " << h(0, 0) << " xlo xhi\n0 " << h(1, 1) << " ylo yhi\n0 " << h(2, 2) << " zlo zhi\n"
     << h(0, 1) << ' ' << h(0, 2) << ' ' << h(1, 2) << " xy xz yz\n\nAtoms # sphere\n\n";
  std::vector<Vec3> x(c.grains.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    {
      Vec3 s = h_inv * c.grains.x[i];
      for (int k = 0; k < 3; ++k)
        s[k] -= std::floor(s[k]);
      x[i] = h * s;
      os << i + 1 << " 1 " << 2.0 * c.grains.r[i] << ' ' << c.grains.m[i] / (4.0 / 3.0 * law::pi * std::pow(c.grains.r[i], 3))
         << ' ' << x[i][0] << ' ' << x[i][1] << ' ' << x[i][2] << '\n';
    }
  os << "\nVelocities\n\n";
  for (std::size_t i = 0; i < x.size(); ++i)
    {
      const Vec3 &v = c.grains.v[i], &w = c.grains.w[i];
      os << i + 1 << ' ' << v[0] + x[i][1] << ' ' << v[1] << ' ' << v[2] << ' ' << w[0] << ' ' << w[1] << ' '
         << w[2] - 0.5 << '\n';
    }
  io::write_file_atomically(path, os.str());
}

/// The numbers of the last 'Loop time' of a LAMMPS log: its wall time, the thermo line printed
/// at its end (step atoms pressure contacts), and the task timing breakdown after it.
LammpsRun parse_log(const std::string &path, std::size_t n)
{
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);)
    lines.push_back(l);
  std::size_t loop = lines.size();
  for (std::size_t k = 0; k < lines.size(); ++k)
    if (lines[k].rfind("Loop time of ", 0) == 0)
      loop = k;
  if (loop == lines.size() || loop == 0)
    throw RunError("LAMMPS log '" + path + "' has no 'Loop time' line: LAMMPS failed (see the log)");
  LammpsRun r;
  int procs = 0, steps = 0, atoms = 0;
  if (std::sscanf(lines[loop].c_str(), "Loop time of %lf on %d procs for %d steps with %d atoms", &r.loop_s, &procs,
                  &steps, &atoms) != 4 || steps != timed_steps || atoms != static_cast<int>(n) || procs != 1)
    throw RunError("LAMMPS log '" + path + "': unexpected line '" + lines[loop] + "'");
  long step = 0, natoms = 0;
  double contacts = 0.0;
  if (std::sscanf(lines[loop - 1].c_str(), "%ld %ld %lf %lf", &step, &natoms, &r.pressure, &contacts) != 4)
    throw RunError("LAMMPS log '" + path + "': no thermo line before '" + lines[loop] + "'");
  r.contacts_per_grain = contacts / static_cast<double>(n);
  for (std::size_t k = loop + 1; k < lines.size(); ++k)
    for (const char *name : {"Pair", "Neigh", "Comm", "Modify", "Output", "Other"})
      if (lines[k].rfind(name, 0) == 0 && lines[k].find('|') != std::string::npos)
        r.shares.emplace_back(name, std::stod(lines[k].substr(lines[k].rfind('|') + 1)));
  return r;
}

LammpsRun run_lammps(const std::string &lmp, const std::string &dir, const std::string &data, const PeriodicCell &c,
                     double gamma_n, double skin, int round)
{
  const std::string log = dir + "/log_" + std::to_string(c.grains.size()) + "_" + std::to_string(round) + ".lammps";
  std::ostringstream cmd;
  cmd.precision(17);
  // Paths in single quotes: the source tree may sit under a directory with spaces.
  cmd << '\'' << lmp << "' -in '" << MENISCUS_LAMMPS_INPUT << "' -log '" << log << "' -screen none -var data '" << data
      << "' -var kn " << c.material.normal_stiffness << " -var gamman " << gamma_n << " -var dt " << c.dt
      << " -var skin " << skin << " > '" << dir << "/stdout.txt' 2>&1";
  if (std::system(cmd.str().c_str()) != 0)
    throw RunError("LAMMPS failed: '" + cmd.str() + "' (log '" + log + "')");
  return parse_log(log, c.grains.size());
}

MeniscusRun run_meniscus(const PeriodicCell &warm)
{
  PeriodicCell c = warm;
  const auto   t0   = std::chrono::steady_clock::now();
  const double cpu0 = bench::cpu_seconds();
  c.run(timed_steps);
  MeniscusRun r;
  r.wall_s             = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu_s              = bench::cpu_seconds() - cpu0;
  r.pressure           = mean_pressure(c.stress());
  r.contacts_per_grain = 2.0 * c.n_contacts() / static_cast<double>(c.grains.size());
  return r;
}

struct Scene
{
  std::size_t              n;
  PeriodicCell             warm;
  std::string              data;
  double                   gamma_n, skin;
  std::vector<LammpsRun>   lammps;
  std::vector<MeniscusRun> ours;
};
} // namespace

int main(int argc, char **argv)
{
  if (!bench::output_argument_ok(argv[0], argc > 1 ? argv[1] : nullptr, "OUT.json [sizes...]"))
    return 2;
  std::vector<std::size_t> sizes;
  if (!bench::size_arguments(argc, argv, 2, {1000, 8000}, sizes))
    return 2;
  const char *lmp_env = std::getenv("LMP");
  const std::string lmp = lmp_env && *lmp_env ? lmp_env : "lmp";
  // Debian's LAMMPS is an MPI program; Open MPI refuses to start as root without these.
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 0);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 0);
  char templ[] = "/tmp/meniscus_lammps.XXXXXX";
  if (!mkdtemp(templ))
    {
      std::fprintf(stderr, "%s: cannot create a work directory under /tmp\n", argv[0]);
      return 1;
    }
  const std::string dir = templ;
  try
    {
      std::vector<Scene> scenes;
      for (std::size_t n : sizes)
        {
          Scene sc{n, bench::prepared_scene(n), dir + "/scene_" + std::to_string(n) + ".data", 0.0, 0.0, {}, {}};
          // LAMMPS starts from the prepared packing and warms up by its own 2000 steps, as
          // Meniscus does below.
          write_data_file(sc.warm, sc.data);
          const Grains &g = sc.warm.grains;
          const double  m_mean = std::accumulate(g.m.begin(), g.m.end(), 0.0) / g.size();
          const double  k_n    = sc.warm.material.normal_stiffness;
          // e = 0.5 for two grains of the mean mass: gamma_n = 2 zeta sqrt(k_n / m_eff).
          sc.gamma_n = 2.0 * sc.warm.material.damping_ratio * std::sqrt(k_n / (0.5 * m_mean));
          sc.skin    = sc.warm.skin_factor * 2.0 * std::accumulate(g.r.begin(), g.r.end(), 0.0) / g.size();
          sc.warm    = bench::warmed_up_scene(sc.warm, false);
          std::printf("# %zu grains: dt %.4g s, skin %.4g m, LAMMPS gamma_n %.5g 1/s\n", n, sc.warm.dt, sc.skin,
                      sc.gamma_n);
          scenes.push_back(std::move(sc));
        }
      for (int round = 0; round < rounds; ++round)
        for (Scene &sc : scenes)
          {
            // Alternate which code goes first, so that neither always follows the other.
            if (round % 2 == 0)
              sc.lammps.push_back(run_lammps(lmp, dir, sc.data, sc.warm, sc.gamma_n, sc.skin, round));
            sc.ours.push_back(run_meniscus(sc.warm));
            if (round % 2 == 1)
              sc.lammps.push_back(run_lammps(lmp, dir, sc.data, sc.warm, sc.gamma_n, sc.skin, round));
          }
      std::printf("%6s %14s %14s %8s %12s %12s %12s %12s\n", "N", "Meniscus p-s/s", "LAMMPS p-s/s", "ratio",
                  "contacts/g M", "contacts/g L", "p M [Pa]", "p L [Pa]");
      std::vector<io::Json> rows;
      for (const Scene &sc : scenes)
        {
          std::vector<double> ratio, ours, theirs;
          for (int k = 0; k < rounds; ++k)
            {
              const double pm = timed_steps * sc.n / sc.ours[k].wall_s, pl = timed_steps * sc.n / sc.lammps[k].loop_s;
              ours.push_back(pm);
              theirs.push_back(pl);
              ratio.push_back(pm / pl);
            }
          const MeniscusRun &m = sc.ours.front();
          const LammpsRun   &l = sc.lammps.front();
          std::printf("%6zu %14.4g %14.4g %8.2f %12.2f %12.2f %12.0f %12.0f\n", sc.n, bench::median(ours),
                      bench::median(theirs), bench::median(ratio), m.contacts_per_grain, l.contacts_per_grain,
                      m.pressure, l.pressure);
          std::printf("%6s   ratio by round:", "");
          for (double r : ratio)
            std::printf(" %.2f", r);
          std::printf("; LAMMPS time shares:");
          io::Json shares;
          for (const auto &[name, pct] : l.shares)
            {
              std::printf(" %s %.1f %%", name.c_str(), pct);
              shares.set(name, pct);
            }
          std::printf("\n");
          io::Json j;
          j.set("n_grains", static_cast<long>(sc.n));
          j.set("meniscus_particle_steps_per_s", bench::median(ours));
          j.set("lammps_particle_steps_per_s", bench::median(theirs));
          j.set("meniscus_over_lammps", bench::median(ratio));
          j.set("meniscus_over_lammps_rounds", ratio);
          j.set("meniscus_particle_steps_per_s_rounds", ours);
          j.set("lammps_particle_steps_per_s_rounds", theirs);
          j.set("meniscus_contacts_per_grain", m.contacts_per_grain);
          j.set("lammps_contacts_per_grain", l.contacts_per_grain);
          j.set("meniscus_mean_pressure_Pa", m.pressure);
          j.set("lammps_mean_pressure_Pa", l.pressure);
          j.set("meniscus_cpu_over_wall", m.cpu_s / m.wall_s);
          j.set("lammps_time_shares_percent", shares);
          j.set("lammps_gamma_n_per_s", sc.gamma_n);
          j.set("skin_m", sc.skin);
          j.set("dt_s", sc.warm.dt);
          rows.push_back(j);
        }
      io::Json out;
      out.set("benchmark", "lammps_compare");
      out.set("scene", "the dry throughput scene of dem_throughput (Cundall-Strack k_t = 2/7 k_n, mu = 0.4, "
                       "simple shear L_xy = 1/s), the same prepared packing in both codes; LAMMPS: pair "
                       "gran/hooke/history, nve/sphere, fix deform xy erate 1 remap v");
      out.set("timing", "particle-steps/s = N * 10000 / wall time of the 10000 timed steps (LAMMPS: its Loop "
                        "time), median over " + std::to_string(rounds) + " rounds; ratio = Meniscus over LAMMPS "
                        "within a round, median over the rounds");
      out.set("differences", "LAMMPS: one gamma_n for all pairs (e = 0.5 for two grains of the mean mass); "
                             "Debian's LAMMPS built for generic x86-64, Meniscus as built (-march=native unless "
                             "MENISCUS_NATIVE=OFF)");
      out.set("results", rows);
      bench::write_results(argv[1], out);
    }
  catch (const std::exception &e)
    {
      std::fprintf(stderr, "%s: %s (work files kept in %s)\n", argv[0], e.what(), dir.c_str());
      return 1;
    }
  std::filesystem::remove_all(dir);
  return 0;
}
