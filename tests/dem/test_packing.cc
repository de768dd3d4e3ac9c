// Preparation reaches its targets; exact save/load/continue.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "common.h"

using namespace meniscus::dem;
using namespace meniscus::dem::testing;

TEST(Packing, PreparationReachesTargetPressure)
{
  const PeriodicCell &c = loaded_packing();
  EXPECT_NEAR(mean_pressure(c.stress()), 1000.0, 0.02 * 1000.0);
  EXPECT_GT(c.solid_fraction(), 0.55);
  EXPECT_LT(c.solid_fraction(), 0.70);
  EXPECT_GT(2.0 * c.n_contacts() / c.grains.size(), 4.0); // jammed
}

TEST(Packing, PreparationReachesTargetSolidFraction)
{
  PeriodicCell c;
  Program prog;
  prog.progress = false;
  Stage s;
  s.kind = StageKind::prepare;
  s.prepare.n_grains = 150;
  s.prepare.target_solid_fraction = 0.5; // below jamming: a loose gas at rest
  s.local_damping = 0.7;
  prog.stages.push_back(s);
  ProgramRunner(c, prog).run();
  EXPECT_NEAR(c.solid_fraction(), 0.5, 2e-3);
}

TEST(Packing, SaveLoadContinueIsBitwise)
{
  // A sheared, wet, frictional cell: exercises springs, bridges and the neighbour list.
  PeriodicCell a = loaded_packing();
  a.set_water_content(0.01);
  a.L(0, 1) = 0.5;
  a.run(3000);
  const std::string file = ::testing::TempDir() + "/meniscus_cell_test.cell";
  a.save(file);
  PeriodicCell b;
  b.load(file);
  a.run(4000);
  b.run(4000);
  ASSERT_EQ(a.grains.size(), b.grains.size());
  for (std::size_t i = 0; i < a.grains.size(); ++i)
    {
      ASSERT_EQ(a.grains.x[i], b.grains.x[i]) << i;
      ASSERT_EQ(a.grains.v[i], b.grains.v[i]) << i;
      ASSERT_EQ(a.grains.w[i], b.grains.w[i]) << i;
    }
  EXPECT_EQ(a.stress(), b.stress());
  EXPECT_EQ(a.water.free, b.water.free);
  EXPECT_GT(a.n_bridges(), 0);
  std::filesystem::remove(file);
}

TEST(Packing, SphereListRoundTrip)
{
  const PeriodicCell &a = loaded_packing();
  const std::string file = ::testing::TempDir() + "/meniscus_spheres.txt";
  write_sphere_list(a, file);
  PeriodicCell b;
  read_sphere_list(b, file, 2600.0);
  ASSERT_EQ(b.grains.size(), a.grains.size());
  EXPECT_LT((b.h - a.h).norm(), 1e-15);
  for (std::size_t i = 0; i < a.grains.size(); ++i)
    EXPECT_LT((b.grains.x[i] - a.grains.x[i]).norm(), 1e-15);
  std::filesystem::remove(file);
}

TEST(Packing, BadCellFilesAreRefused)
{
  const std::string dir = ::testing::TempDir();
  auto write = [&](const std::string &name, const std::string &text) {
    std::FILE *f = std::fopen((dir + name).c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
    return dir + name;
  };
  PeriodicCell c;
  EXPECT_THROW(c.load(dir + "/does_not_exist.cell"), InputError);
  EXPECT_THROW(c.load(write("/empty.cell", "")), InputError);
  EXPECT_THROW(c.load(write("/wrong.cell", "hello 1\n")), InputError);
  EXPECT_THROW(c.load(write("/version.cell", "meniscus-cell 99\n")), InputError);
  // truncated: a valid file cut in the middle
  PeriodicCell a = loaded_packing();
  a.save(dir + "/full.cell");
  std::ifstream is(dir + "/full.cell");
  std::string all((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  EXPECT_THROW(c.load(write("/cut.cell", all.substr(0, all.size() / 2))), InputError);
}
