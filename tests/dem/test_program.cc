// The stages of a loading program (meniscus rve) against what they promise: a cyclic stage
// closes its cycles at the amplitude asked, a path stage accumulates exactly its increments, a
// water stage wets and dries the cell at the held control.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "common.h"
#include "dem/program.h"

using namespace meniscus::dem;
using namespace meniscus::dem::testing;

namespace
{
/// A program that starts from the shared loaded packing (saved to a cell file, so the
/// preparation stage loads it exactly) and then runs `stage`.
struct Started
{
  Program     program;
  PeriodicCell cell;
  explicit Started(const std::string &name, std::int64_t output_interval = 0)
  {
    const std::string dir  = ::testing::TempDir() + "/program_" + name;
    const std::string file = ::testing::TempDir() + "/program_" + name + ".cell";
    loaded_packing().save(file);
    program.progress = false;
    if (output_interval > 0)
      {
        program.output_directory = dir;
        program.output_interval  = output_interval;
      }
    Stage prepare;
    prepare.kind              = StageKind::prepare;
    prepare.prepare.cell_file = file;
    program.stages.push_back(prepare);
  }
};

/// Column `name` of a history.csv.
std::vector<double> column(const std::string &path, const std::string &name)
{
  std::ifstream is(path);
  std::string   line;
  std::getline(is, line);
  std::vector<std::string> head;
  for (std::size_t a = 0, b; a <= line.size(); a = b + 1)
    {
      b = line.find(',', a);
      if (b == std::string::npos)
        b = line.size();
      head.push_back(line.substr(a, b - a));
    }
  const auto k = std::find(head.begin(), head.end(), name) - head.begin();
  std::vector<double> v;
  while (std::getline(is, line))
    {
      std::size_t a = 0;
      for (long c = 0; c < k; ++c)
        a = line.find(',', a) + 1;
      v.push_back(std::stod(line.substr(a)));
    }
  return v;
}
} // namespace

TEST(ProgramStages, CyclicStageClosesItsCyclesAtTheAmplitude)
{
  Started s("cyclic", 1);
  Stage   cyclic;
  cyclic.kind      = StageKind::cyclic;
  cyclic.label     = "cyclic";
  cyclic.cyclic_i  = 0;
  cyclic.cyclic_j  = 1;
  cyclic.amplitude = 1e-3;
  cyclic.cycles    = 2;
  cyclic.rate      = cyclic.amplitude / (100 * loaded_packing().dt); // 100 steps per quarter cycle
  s.program.stages.push_back(cyclic);
  const Mat3 h0 = loaded_packing().h;
  const auto reports = ProgramRunner(s.cell, s.program).run();
  ASSERT_EQ(reports.size(), 2u);
  EXPECT_EQ(reports[1].steps, 2 * 4 * 100); // 0 -> +a -> 0 -> -a -> 0, twice
  const Mat3 F = s.cell.h * h0.inverse();
  EXPECT_LT((F - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12); // back where it started
  // The history (every step) reaches +-a/2 in the symmetric
  // shear strain, and no farther.
  const auto e = column(s.program.output_directory + "/history.csv", "strain_xy [-]");
  ASSERT_FALSE(e.empty());
  EXPECT_NEAR(*std::max_element(e.begin(), e.end()), 0.5e-3, 1e-9);
  EXPECT_NEAR(*std::min_element(e.begin(), e.end()), -0.5e-3, 1e-9);
}

TEST(ProgramStages, PathStageAccumulatesItsIncrements)
{
  const std::string csv = ::testing::TempDir() + "/program_path.csv";
  {
    std::ofstream os(csv);
    os << "# xx xy xz yx yy yz zx zy zz\n"
       << "-1e-4 2e-4 0 0 0 0 0 0 0\n"
       << "-1e-4 0 0 0 5e-5 0 0 0 0\n"
       << "0 -2e-4 0 0 0 0 0 0 1e-4\n";
  }
  Started s("path");
  Stage   path;
  path.kind       = StageKind::path;
  path.label      = "path";
  path.increments = read_increments(csv);
  path.rate       = 1e-4 / (20 * loaded_packing().dt); // 20 steps per 1e-4
  s.program.stages.push_back(path);
  const Mat3 strain0 = loaded_packing().strain;
  const auto reports = ProgramRunner(s.cell, s.program).run();
  Mat3 sum = Mat3::Zero();
  for (const Mat3 &h : path.increments)
    sum += h;
  const Mat3 expected = 0.5 * (sum + sum.transpose());
  EXPECT_LT((s.cell.strain - strain0 - expected).cwiseAbs().maxCoeff(), 1e-15);
  // The largest component of each row sets its steps: 40 + 20 + 40, each possibly one more
  // where the quotient rounds up past a whole number.
  EXPECT_GE(reports[1].steps, 100);
  EXPECT_LE(reports[1].steps, 103);
  std::remove(csv.c_str());
}

TEST(ProgramStages, WaterStagesWetAndDryTheCellAtTheHeldControl)
{
  Started s("water");
  Stage   wet;
  wet.kind                   = StageKind::water;
  wet.label                  = "wet";
  wet.water_content          = 0.01;
  wet.local_damping          = 0.7;
  wet.relax.stress_tolerance = 1e-2;
  s.program.stages.push_back(wet);
  const Mat3 h0 = loaded_packing().h;
  const auto wetted = ProgramRunner(s.cell, s.program).run();
  ASSERT_EQ(wetted.size(), 2u);
  EXPECT_TRUE(wetted[1].converged);
  // Wetting bridges the contacts; the bridges pull (a tensile capillary stress, p_cap < 0),
  // and the water is all in them or free.
  EXPECT_GT(wetted[1].n_bridges, 0.8 * loaded_packing().n_contacts());
  EXPECT_LT(mean_pressure(s.cell.stress_capillary()), 0.0);
  EXPECT_NEAR(s.cell.water_in_bridges() + s.cell.water.free, s.cell.water.total, 1e-12 * s.cell.water.total);
  EXPECT_GT(s.cell.water.total, 0.0);

  // Drying (a program of that one stage, on the wet cell) removes every bridge and the water.
  Program drying   = s.program;
  Stage   dry      = wet;
  dry.label         = "dry";
  dry.water_content = 0.0;
  drying.stages     = {dry};
  const auto dried  = ProgramRunner(s.cell, drying).run();
  ASSERT_EQ(dried.size(), 1u);
  EXPECT_EQ(dried[0].n_bridges, 0);
  EXPECT_EQ(s.cell.n_bridges(), 0);
  EXPECT_EQ(s.cell.water.total, 0.0);
  EXPECT_EQ(mean_pressure(s.cell.stress_capillary()), 0.0);
  // The control held the cell in both stages: no strain.
  EXPECT_EQ((s.cell.h - h0).cwiseAbs().maxCoeff(), 0.0);
}

// A shear component under stress control: the servo shears the cell until sigma_xy sits on its
// target (the relaxation ends only there, within the pressure tolerance), with the normal
// stresses held by their own servos. A frictional packing carries it by shearing, so the cell
// must have moved in xy, and in the direction of the stress.
TEST(ProgramStages, StressDrivenShearComponentReachesItsTarget)
{
  Started s("shear_servo"); // the cell file's material: Cundall-Strack, k_t = 2/7 k_n
  Stage   hold;
  hold.kind          = StageKind::relax;
  hold.label         = "shear stress";
  hold.local_damping = 0.7;
  hold.friction      = 0.4;
  const double p = mean_pressure(loaded_packing().stress());
  for (int a = 0; a < 6; ++a)
    {
      hold.control.stress_driven[a] = true;
      hold.control.target_stress[a] = a < 3 ? -p : 0.0;
    }
  hold.control.target_stress[5] = 0.2 * p; // tension positive: +xy
  hold.control.max_rate         = 1e-4 / loaded_packing().dt;
  hold.relax.max_steps          = 200000;
  s.program.stages.push_back(hold);
  const Mat3 h0 = loaded_packing().h;
  const auto reports = ProgramRunner(s.cell, s.program).run();
  ASSERT_EQ(reports.size(), 2u);
  EXPECT_TRUE(reports[1].converged) << reports[1].steps << " steps";
  const Mat3 &sigma = reports[1].stress;
  const double tol  = hold.prepare.pressure_tolerance * p;
  EXPECT_NEAR(sigma(0, 1), 0.2 * p, tol);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(sigma(a, a), -p, tol);
  const Mat3 F = s.cell.h * h0.inverse();
  EXPECT_GT(F(0, 1) + F(1, 0), 1e-5); // sheared towards +xy
}

TEST(ProgramStages, CellFileKeepsItsTimeStepUnlessAskedForTheFactor)
{
  // The saved dt is the preparation's; a factor that gives another dt shows which one is used.
  const double saved = loaded_packing().dt, critical = loaded_packing().critical_time_step();
  const double factor = 0.5 * saved / critical;
  for (bool keep : {true, false})
    {
      Started s(keep ? "keep_dt" : "factor_dt");
      s.program.time_step_factor     = factor;
      s.program.keep_saved_time_step = keep;
      ProgramRunner(s.cell, s.program).run();
      EXPECT_EQ(s.cell.dt, keep ? saved : factor * critical) << "keep saved time step = " << keep;
    }
}
