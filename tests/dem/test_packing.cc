// Preparation reaches its targets; exact save/load/continue.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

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

TEST(Packing, BinaryImageIsTheTextState)
{
  // The binary image (PeriodicCell::pack, used for migration and checkpoints) must give what
  // the text gives: the same serialize() text at once, the same state after more steps; wet and
  // dry (the image holds bridge volumes only in wet cells).
  for (const double w : {0.0, 0.01})
    {
      PeriodicCell a = loaded_packing();
      if (w > 0.0)
        a.set_water_content(w);
      a.L(0, 1) = 0.5;
      a.run(3000);
      std::vector<char> image = {'x'}; // an image appended after other data, as in a checkpoint
      a.pack(image);
      std::size_t position = 1;
      PeriodicCell b;
      b.unpack(image, position);
      EXPECT_EQ(position, image.size()) << "w = " << w;
      PeriodicCell t;
      t.deserialize(a.serialize(), "text");
      ASSERT_EQ(b.serialize(), a.serialize()) << "w = " << w;
      t.run(2000);
      b.run(2000);
      EXPECT_EQ(b.serialize(), t.serialize()) << "w = " << w;
      EXPECT_EQ(b.stress(), t.stress()) << "w = " << w;
      EXPECT_EQ(w > 0.0, b.n_bridges() > 0) << "w = " << w;
      // A short buffer is refused, not read past its end.
      for (const std::size_t cut : {std::size_t{10}, image.size() / 2, image.size() - 1})
        {
          std::vector<char> short_image(image.begin(), image.begin() + cut);
          std::size_t       at = 1;
          PeriodicCell      c;
          EXPECT_THROW(c.unpack(short_image, at), InputError) << "cut at " << cut;
        }
    }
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

namespace
{
/// Kolmogorov-Smirnov distance of a sample from a continuous distribution function.
template <class Cdf>
double ks_distance(std::vector<double> x, Cdf cdf)
{
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double       d = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k)
    d = std::max({d, std::abs(cdf(x[k]) - k / n), std::abs(cdf(x[k]) - (k + 1) / n)});
  return d;
}

std::vector<double> diameters(const SizeSpec &spec, std::size_t n)
{
  Random rng(2026);
  return sample_diameters(spec, n, rng);
}
} // namespace

// Each size distribution against its closed-form distribution function. The bound is the
// Kolmogorov-Smirnov critical distance at the 0.1 % level, 1.95 / sqrt(n): a correct sampler
// fails it once in a thousand seeds (the seed is fixed, so the test is deterministic), a
// sampler off by a few percent in any quantile fails it always at n = 1e5.
TEST(Packing, SizeDistributionsMatchTheirDistributionFunctions)
{
  const std::size_t n = 100000;
  const double      bound = 1.95 / std::sqrt(static_cast<double>(n));
  SizeSpec          s;
  s.d_min = 0.8e-3;
  s.d_max = 2.5e-3;

  s.kind = SizeDistribution::uniform;
  const auto u = diameters(s, n);
  EXPECT_LT(ks_distance(u, [&](double d) { return (d - s.d_min) / (s.d_max - s.d_min); }), bound);

  // Equal solid volume per diameter interval: pdf ∝ D^-3, F(D) = (D_min^-2 - D^-2) / (D_min^-2 - D_max^-2).
  s.kind = SizeDistribution::uniform_volume;
  const auto v = diameters(s, n);
  const double a = 1 / (s.d_min * s.d_min), b = 1 / (s.d_max * s.d_max);
  EXPECT_LT(ks_distance(v, [&](double d) { return (a - 1 / (d * d)) / (a - b); }), bound);
  // ... hence half the solid volume in grains below the middle diameter (to 1 %: the volume
  // fraction of n = 1e5 grains scatters by ~0.2 %).
  double below = 0, total = 0;
  for (double d : v)
    {
      total += d * d * d;
      below += d < 0.5 * (s.d_min + s.d_max) ? d * d * d : 0.0;
    }
  EXPECT_NEAR(below / total, 0.5, 0.01);

  // Log-normal, truncated to [d_min, d_max]: ln D is normal (ln median, sigma) conditioned on
  // the interval.
  s.kind   = SizeDistribution::lognormal;
  s.median = 1.5e-3;
  s.sigma  = 0.3;
  const auto l = diameters(s, n);
  const auto phi = [&](double d) { return 0.5 * std::erfc(-(std::log(d / s.median)) / (s.sigma * std::sqrt(2.0))); };
  EXPECT_LT(ks_distance(l, [&](double d) { return (phi(d) - phi(s.d_min)) / (phi(s.d_max) - phi(s.d_min)); }), bound);
  EXPECT_GE(*std::min_element(l.begin(), l.end()), s.d_min);
  EXPECT_LE(*std::max_element(l.begin(), l.end()), s.d_max);

  // The seed makes a packing's sizes reproducible.
  EXPECT_EQ(diameters(s, 1000), diameters(s, 1000));
}

// A sphere list may give each grain its density (a fifth number); the cell's masses, its mean
// solid density and its water follow, a round trip keeps them, and a bad density is refused
// with its line.
TEST(Packing, SphereListWithPerGrainDensities)
{
  const double r1 = 1e-3, r2 = 1.5e-3, rho1 = 2600, rho2 = 7800, rho_default = 2000;
  std::istringstream list("# cell 0.01 0 0 0 0.01 0 0 0 0.01\n"
                          "0.002 0.002 0.002 0.001 2600\n"
                          "0.006 0.006 0.006 0.0015 7800\n"
                          "0.002 0.007 0.004 0.001\n");
  PeriodicCell c;
  read_sphere_list(c, list, "test list", rho_default);
  ASSERT_EQ(c.grains.size(), 3u);
  const double v1 = 4.0 / 3.0 * law::pi * r1 * r1 * r1, v2 = 4.0 / 3.0 * law::pi * r2 * r2 * r2;
  EXPECT_NEAR(c.grains.m[0], rho1 * v1, 1e-14 * rho1 * v1);
  EXPECT_NEAR(c.grains.m[1], rho2 * v2, 1e-14 * rho2 * v2);
  EXPECT_NEAR(c.grains.m[2], rho_default * v1, 1e-14 * rho_default * v1); // no fifth number
  const double mean = (rho1 * v1 + rho2 * v2 + rho_default * v1) / (2 * v1 + v2);
  EXPECT_NEAR(c.material.density, mean, 1e-12 * mean);

  // w is the mass of water over the mass of the grains, whatever their densities.
  c.initialize();
  c.set_water_content(0.01);
  const double m_solid = c.grains.m[0] + c.grains.m[1] + c.grains.m[2];
  EXPECT_NEAR(c.water.total, 0.01 * m_solid / c.material.water_density, 1e-12 * c.water.total);

  const std::string path = ::testing::TempDir() + "/densities.txt";
  write_sphere_list(c, path);
  PeriodicCell back;
  read_sphere_list(back, path, 1.0); // every line carries its density: the default is unused
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_NEAR(back.grains.m[i], c.grains.m[i], 1e-14 * c.grains.m[i]);
  EXPECT_NEAR(back.material.density, mean, 1e-12 * mean);
  std::remove(path.c_str());

  std::istringstream bad("0.002 0.002 0.002 0.001 2600\n0.006 0.006 0.006 0.0015 -1\n");
  PeriodicCell b;
  try
    {
      read_sphere_list(b, bad, "bad list", rho_default);
      ADD_FAILURE() << "a negative density was accepted";
    }
  catch (const InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("'bad list', line 2: density rho = -1"), std::string::npos) << e.what();
    }
}
