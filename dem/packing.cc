#include "dem/packing.h"

#include <Eigen/LU>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "dem/io.h"

namespace meniscus::dem
{
Random::Random(std::uint64_t seed)
{
  // splitmix64 to seed xoroshiro128+
  auto next = [&seed]() {
    std::uint64_t z = (seed += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  state_[0] = next();
  state_[1] = next();
}

double Random::uniform()
{
  const std::uint64_t s0 = state_[0];
  std::uint64_t       s1 = state_[1];
  const std::uint64_t result = s0 + s1;
  s1 ^= s0;
  state_[0] = ((s0 << 24) | (s0 >> 40)) ^ s1 ^ (s1 << 16);
  state_[1] = (s1 << 37) | (s1 >> 27);
  return static_cast<double>(result >> 11) * 0x1.0p-53;
}

double Random::normal()
{
  // Box-Muller; one value per call keeps the stream simple to reason about.
  const double u1 = 1.0 - uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * law::pi * u2);
}

namespace
{
/// The numbers of one line of a plain-text list, comment ('#') and blanks removed. Throws
/// InputError naming the file, the line and the token when a token is not a finite number.
std::vector<double> numbers_of_line(std::string line, const std::string &what, const std::string &name, int lineno)
{
  const auto hash = line.find('#');
  if (hash != std::string::npos)
    line.resize(hash);
  std::istringstream ls(line);
  std::vector<double> out;
  std::string tok;
  while (ls >> tok)
    {
      char *end = nullptr;
      errno = 0;
      const double v = std::strtod(tok.c_str(), &end);
      if (end != tok.c_str() + tok.size() || !std::isfinite(v) || errno == ERANGE)
        {
          std::string shown = tok.size() > 40 ? tok.substr(0, 40) + "..." : tok;
          for (char &ch : shown)
            if (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) >= 0x7f)
              ch = '?';
          throw InputError(what + " '" + name + "', line " + std::to_string(lineno) + ": '" + shown +
                           "' is not a finite number");
        }
      out.push_back(v);
    }
  return out;
}
} // namespace

std::vector<double> read_diameter_list(std::istream &is, const std::string &name)
{
  std::string line;
  int lineno = 0;
  std::vector<double> pool;
  while (std::getline(is, line))
    {
      ++lineno;
      const auto v = numbers_of_line(line, "diameter list", name, lineno);
      if (v.empty())
        continue;
      if (v.size() != 1)
        throw InputError("diameter list '" + name + "', line " + std::to_string(lineno) + ": " +
                         std::to_string(v.size()) + " numbers, expected one diameter [m] per line");
      if (!(v[0] > 0.0))
        throw InputError("diameter list '" + name + "', line " + std::to_string(lineno) + ": diameter " +
                         std::to_string(v[0]) + " m is not allowed (must be > 0 m)");
      pool.push_back(v[0]);
    }
  if (pool.empty())
    throw InputError("diameter list '" + name + "' holds no diameter");
  return pool;
}

std::vector<double> sample_diameters(const SizeSpec &spec, std::size_t n, Random &rng)
{
  std::vector<double> d;
  d.reserve(n);
  if (spec.kind != SizeDistribution::list)
    {
      if (!(spec.d_min > 0.0) || !(spec.d_max >= spec.d_min))
        throw InputError("grain diameters: need 0 < minimum diameter <= maximum diameter, got [" +
                         std::to_string(spec.d_min) + ", " + std::to_string(spec.d_max) + "] m");
    }
  switch (spec.kind)
    {
      case SizeDistribution::uniform:
        for (std::size_t k = 0; k < n; ++k)
          d.push_back(spec.d_min + (spec.d_max - spec.d_min) * rng.uniform());
        break;
      case SizeDistribution::uniform_volume:
        {
          const double a = 1.0 / (spec.d_min * spec.d_min), b = 1.0 / (spec.d_max * spec.d_max);
          for (std::size_t k = 0; k < n; ++k)
            d.push_back(1.0 / std::sqrt(a - rng.uniform() * (a - b)));
          break;
        }
      case SizeDistribution::lognormal:
        {
          if (!(spec.median > 0.0) || !(spec.sigma >= 0.0))
            throw InputError("lognormal diameters: median must be > 0 m and sigma >= 0");
          std::size_t tries = 0;
          while (d.size() < n)
            {
              const double x = spec.median * std::exp(spec.sigma * rng.normal());
              if (x >= spec.d_min && x <= spec.d_max)
                d.push_back(x);
              if (++tries > 1000 * n + 1000)
                throw InputError("lognormal diameters: [minimum, maximum] diameter keeps too few samples");
            }
          break;
        }
      case SizeDistribution::list:
        {
          std::ifstream is(spec.list_file);
          if (!is)
            throw InputError("diameter list '" + spec.list_file + "' cannot be opened");
          const std::vector<double> pool = read_diameter_list(is, spec.list_file);
          for (std::size_t k = 0; k < n; ++k)
            d.push_back(pool[k % pool.size()]);
          break;
        }
    }
  std::sort(d.begin(), d.end(), std::greater<double>());
  return d;
}

void make_gas(PeriodicCell &cell, const std::vector<double> &diameters, double density,
              double phi0, Random &rng)
{
  if (!(phi0 > 0.0 && phi0 <= 0.45))
    throw InputError("initial solid fraction = " + std::to_string(phi0) +
                     " is not allowed: random insertion needs (0, 0.45]");
  double vs = 0.0;
  for (double d : diameters)
    vs += law::pi / 6.0 * d * d * d;
  const double side = std::cbrt(vs / phi0);
  cell.h = side * Mat3::Identity();
  cell.grains = Grains{};
  // Insertion on a coarse grid of buckets keeps the overlap check local.
  const double dmax  = diameters.front();
  const int    nb    = std::max(1, static_cast<int>(side / dmax));
  const double bsize = side / nb;
  std::vector<std::vector<int>> bucket(static_cast<std::size_t>(nb) * nb * nb);
  auto bucket_of = [&](double c) { return std::clamp(static_cast<int>(c / bsize), 0, nb - 1); };
  for (double d : diameters)
    {
      const double r = 0.5 * d;
      bool placed = false;
      for (int attempt = 0; attempt < 20000 && !placed; ++attempt)
        {
          const Vec3 p(side * rng.uniform(), side * rng.uniform(), side * rng.uniform());
          const int  b[3] = {bucket_of(p[0]), bucket_of(p[1]), bucket_of(p[2])};
          bool ok = true;
          for (int a = -1; a <= 1 && ok; ++a)
            for (int c = -1; c <= 1 && ok; ++c)
              for (int e = -1; e <= 1 && ok; ++e)
                {
                  const int q = ((b[0] + a + nb) % nb * nb + (b[1] + c + nb) % nb) * nb + (b[2] + e + nb) % nb;
                  for (int j : bucket[q])
                    {
                      Vec3 dx = cell.grains.x[j] - p;
                      for (int k = 0; k < 3; ++k)
                        dx[k] -= side * std::round(dx[k] / side);
                      const double lim = cell.grains.r[j] + r;
                      if (dx.squaredNorm() < lim * lim)
                        {
                          ok = false;
                          break;
                        }
                    }
                }
          if (ok)
            {
              bucket[(b[0] * nb + b[1]) * nb + b[2]].push_back(static_cast<int>(cell.grains.size()));
              cell.grains.add(p, r, density);
              placed = true;
            }
        }
      if (!placed)
        throw InputError("cannot insert grain " + std::to_string(cell.grains.size()) + " of diameter " +
                         std::to_string(d) + " m at initial solid fraction " + std::to_string(phi0) +
                         ": lower it");
    }
  // Inserted in order of size at random places; numbered in space order for the pair loop.
  cell.grains.sort_spatially(cell.h);
}

void write_sphere_list(const PeriodicCell &cell, const std::string &path)
{
  std::ostringstream os;
  os.precision(17);
  os << "# cell";
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      os << ' ' << cell.h(a, b);
  // A fifth column only when some grain's density differs from the material's: lists of one
  // density stay the plain 'x y z r' other codes read.
  const Grains &g = cell.grains;
  const auto density_of = [&g](std::size_t i) { return g.m[i] / (4.0 / 3.0 * law::pi * g.r[i] * g.r[i] * g.r[i]); };
  bool own_densities = false;
  for (std::size_t i = 0; i < g.size(); ++i)
    own_densities |= std::abs(density_of(i) - cell.material.density) > 1e-12 * cell.material.density;
  os << (own_densities ? "\n# x y z r [m] rho [kg/m^3]\n" : "\n# x y z r [m]\n");
  for (std::size_t i = 0; i < g.size(); ++i)
    {
      os << g.x[i][0] << ' ' << g.x[i][1] << ' ' << g.x[i][2] << ' ' << g.r[i];
      if (own_densities)
        os << ' ' << density_of(i);
      os << '\n';
    }
  io::write_file_atomically(path, os.str());
}

void read_sphere_list(PeriodicCell &cell, const std::string &path, double density)
{
  std::ifstream is(path);
  if (!is)
    throw InputError("sphere list '" + path + "' cannot be opened");
  read_sphere_list(cell, is, path, density);
}

void read_sphere_list(PeriodicCell &cell, std::istream &is, const std::string &path, double density)
{
  auto where = [&](int lineno) { return "sphere list '" + path + "', line " + std::to_string(lineno) + ": "; };
  Grains g;
  Mat3   h = Mat3::Zero();
  bool   have_cell = false, own_densities = false;
  Vec3   lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  std::string line;
  int lineno = 0;
  while (std::getline(is, line))
    {
      ++lineno;
      if (!line.empty() && line.back() == '\r') // written on Windows
        line.pop_back();
      if (line.rfind("# cell ", 0) == 0)
        {
          const auto v = numbers_of_line(line.substr(6), "sphere list", path, lineno);
          if (v.size() != 9)
            throw InputError(where(lineno) + "'# cell' has " + std::to_string(v.size()) +
                             " numbers, expected 9 (the cell matrix, row by row, m)");
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b)
              h(a, b) = v[3 * a + b];
          // The inverse is stored before the test: `h.inverse().allFinite()` as one expression
          // returns false for a plain diagonal matrix with GCC 12, Eigen 3.4 and -march=native.
          const double det = h.determinant();
          const Mat3   inv = h.inverse();
          if (!(det != 0.0) || !std::isfinite(det) || !inv.allFinite())
            throw InputError(where(lineno) + "the cell matrix is singular or too large (allowed: an "
                             "invertible matrix of finite numbers, m)");
          have_cell = true;
          continue;
        }
      const auto v = numbers_of_line(line, "sphere list", path, lineno);
      if (v.empty())
        continue;
      if (v.size() != 4 && v.size() != 5)
        throw InputError(where(lineno) + std::to_string(v.size()) +
                         " numbers, expected 4 or 5: 'x y z r' [m] or 'x y z r rho' (rho [kg/m^3])");
      const Vec3   x(v[0], v[1], v[2]);
      const double r = v[3];
      if (!(r > 0.0))
        throw InputError(where(lineno) + "radius r = " + std::to_string(r) + " m is not allowed (must be > 0 m)");
      const double rho = v.size() == 5 ? v[4] : density;
      if (!(rho > 0.0))
        throw InputError(where(lineno) + "density rho = " + std::to_string(rho) +
                         " kg/m^3 is not allowed (must be > 0 kg/m^3)");
      own_densities |= v.size() == 5;
      g.add(x, r, rho);
      // A radius so small or so large that mass or inertia leave the range of doubles would
      // turn the first force into inf or NaN.
      if (!std::isfinite(g.inv_m.back()) || !std::isfinite(g.inv_inertia.back()) || !(g.inv_inertia.back() > 0.0))
        throw InputError(where(lineno) + "radius r = " + std::to_string(r) +
                         " m gives a mass that is not a finite positive number at density " + std::to_string(rho) +
                         " kg/m^3");
      lo = lo.cwiseMin(x - Vec3::Constant(r));
      hi = hi.cwiseMax(x + Vec3::Constant(r));
    }
  if (g.size() < 2)
    throw InputError("sphere list '" + path + "' holds " + std::to_string(g.size()) +
                     " sphere(s); a periodic cell needs at least 2 lines 'x y z r'");
  if (!have_cell)
    {
      h = (hi - lo).asDiagonal();
      for (auto &x : g.x)
        x -= lo;
      if (!h.allFinite() || !(std::abs(h.determinant()) > 0.0) || !std::isfinite(h.determinant()))
        throw InputError("sphere list '" + path + "': the bounding box of the spheres is not a usable cell");
    }
  else
    {
      // Far outside the given cell (beyond one cell width) is a damaged file or wrong units.
      const Mat3 hinv = h.inverse();
      for (std::size_t i = 0; i < g.size(); ++i)
        {
          const Vec3 s = hinv * g.x[i];
          if (!(s.minCoeff() >= -1.0 && s.maxCoeff() <= 2.0))
            throw InputError("sphere list '" + path + "': sphere " + std::to_string(i + 1) +
                             " lies more than one cell width outside the '# cell' matrix");
        }
    }
  // A cell more than a million largest diameters high holds no packing (a few grains lost in
  // a near-empty box: wrong units or a damaged file), and its neighbour-search bin count would
  // overflow an int (found by fuzz/fuzz_sphere_list).
  double r_max = 0.0;
  for (double r : g.r)
    r_max = std::max(r_max, r);
  const double vol = std::abs(h.determinant());
  for (int k = 0; k < 3; ++k)
    {
      const double height = vol / h.col((k + 1) % 3).cross(h.col((k + 2) % 3)).norm();
      if (!(height <= 1e6 * 2.0 * r_max))
        throw InputError("sphere list '" + path + "': the cell is " + std::to_string(height) +
                         " m high along lattice vector " + std::to_string(k) + ", more than 1e6 times the largest "
                         "diameter " + std::to_string(2.0 * r_max) + " m (wrong units?)");
      // A sphere wider than the cell overlaps its own images (found by fuzz/fuzz_sphere_list:
      // a 6e15 m radius hid an 8e10 m lattice vector from the check above).
      if (!(height >= 2.0 * r_max))
        throw InputError("sphere list '" + path + "': the cell is " + std::to_string(height) +
                         " m high along lattice vector " + std::to_string(k) + ", less than the largest "
                         "diameter " + std::to_string(2.0 * r_max) + " m");
    }
  cell.grains = std::move(g);
  cell.h      = h;
  // Per-grain densities: the material's density becomes their mean over the solid, sum m / sum V,
  // which is what the water content (mass of water over mass of grains) and the inertial
  // number take. Without a fifth column it stays as given, so nothing changes for such lists.
  if (own_densities)
    cell.material.density = mean_solid_density(cell.grains);
}

double mean_solid_density(const Grains &g)
{
  double mass = 0.0, volume = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i)
    {
      mass += g.m[i];
      volume += 4.0 / 3.0 * law::pi * g.r[i] * g.r[i] * g.r[i];
    }
  return mass / volume;
}

double mean_diameter(const Grains &g)
{
  double s = 0.0;
  for (double r : g.r)
    s += 2.0 * r;
  return s / g.size();
}

double polydispersity_factor(const Grains &g)
{
  double s3 = 0.0;
  for (double r : g.r)
    s3 += 8.0 * r * r * r;
  const double d = mean_diameter(g);
  return d * d * d / (s3 / g.size());
}
} // namespace meniscus::dem
