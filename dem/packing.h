// Packing generation and plain sphere-list exchange.
#pragma once

#include <cstdint>
#include <istream>
#include <string>
#include <vector>

#include "dem/cell.h"

namespace meniscus::dem
{
enum class SizeDistribution
{
  uniform,        ///< diameters uniform in [d_min, d_max] (number-weighted)
  uniform_volume, ///< equal solid volume per diameter interval: pdf(D) ∝ D^-3 on [d_min, d_max]
  lognormal,      ///< ln D normal (median, sigma), truncated to [d_min, d_max]
  list            ///< diameters read from a file, one per line
};

struct SizeSpec
{
  SizeDistribution kind = SizeDistribution::uniform;
  double d_min = 1e-3, d_max = 2e-3;    ///< [m]
  double median = 1.5e-3, sigma = 0.2;  ///< lognormal: median diameter [m], sigma of ln D [-]
  std::string list_file;                ///< for `list`
};

/// Reproducible random numbers: a 64-bit Mersenne twister with our own [0,1) mapping, so a seed
/// gives the same packing with any standard library.
class Random
{
public:
  explicit Random(std::uint64_t seed);
  double uniform();
  double normal();

private:
  std::uint64_t state_[2];
};

/// n diameters from the distribution (sorted largest first, the order of insertion).
std::vector<double> sample_diameters(const SizeSpec &spec, std::size_t n, Random &rng);

/// A random non-overlapping gas of the given diameters in a cubic periodic cell at solid
/// fraction phi0 (refused above 0.45, where random insertion jams). Grains at rest.
void make_gas(PeriodicCell &cell, const std::vector<double> &diameters, double density,
              double phi0, Random &rng);

/// Plain sphere list "x y z r" (SI), one sphere per line, '#' comments; the first comment line
/// written by us holds the cell matrix. YADE and LAMMPS users exchange packings this way. When
/// some grain's density differs from the material's, each line has a fifth number, the grain's
/// density rho [kg/m^3].
void write_sphere_list(const PeriodicCell &cell, const std::string &path);
/// Reads a sphere list into grains of the given density [kg/m^3], or of their own where a line
/// has a fifth number; the cell matrix comes from a "# cell h00 h01 ... h22" line or else from
/// the bounding box. With any per-grain density, cell.material.density becomes
/// mean_solid_density() (water content and inertial number use it). Throws InputError.
void read_sphere_list(PeriodicCell &cell, const std::string &path, double density);
/// The same from a stream; `name` labels the messages. Every non-blank, non-comment line must
/// be 4 or 5 finite numbers with r > 0 and rho > 0; anything else is refused with its line number.
void read_sphere_list(PeriodicCell &cell, std::istream &is, const std::string &name, double density);
/// Mean density of the solid, sum m_i / sum (4/3) pi r_i^3 [kg/m^3].
double mean_solid_density(const Grains &g);
/// Diameters of a `list` size distribution, one per line, '#' comments; refused like above [m].
std::vector<double> read_diameter_list(std::istream &is, const std::string &name);

/// Number-mean diameter <D>, and s = <D>^3 / <D^3> (1 when monodisperse), of the grains.
double mean_diameter(const Grains &g);
double polydispersity_factor(const Grains &g);
} // namespace meniscus::dem
