// Exact save and load of a periodic cell (format documented in doc/formats.md).
// Every floating-point number is written as a hexadecimal float, so that loading and
// continuing reproduces the uninterrupted run bit for bit: the neighbour list is stored in its
// order with its histories, together with the displacement record that decides the next rebuild.
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "dem/cell.h"
#include "dem/io.h"

namespace meniscus::dem
{
namespace
{
constexpr const char *magic   = "meniscus-cell";
constexpr int         version = 1;

void put(std::ostream &os, const Vec3 &v) { os << ' ' << v[0] << ' ' << v[1] << ' ' << v[2]; }
void put(std::ostream &os, const Mat3 &m)
{
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      os << ' ' << m(a, b);
}

class Reader
{
public:
  Reader(std::istream &is, const std::string &file) : is_(is), file_(file) {}
  double num(const char *what)
  {
    std::string tok;
    if (!(is_ >> tok))
      fail(std::string("file ends before ") + what + " (truncated?)");
    try
      {
        std::size_t used = 0;
        const double v = std::stod(tok, &used);
        if (used != tok.size() || !std::isfinite(v))
          throw std::invalid_argument(tok);
        return v;
      }
    catch (const std::exception &)
      {
        fail(std::string("cannot read ") + what + " from '" + tok + "'");
      }
    return 0.0;
  }
  long integer(const char *what, long lo, long hi)
  {
    const double v = num(what);
    if (v != std::floor(v) || v < lo || v > hi)
      fail(std::string(what) + " = " + std::to_string(v) + " is not an integer in [" +
           std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<long>(v);
  }
  Vec3 vec(const char *what) { Vec3 v; for (int k = 0; k < 3; ++k) v[k] = num(what); return v; }
  Mat3 mat(const char *what) { Mat3 m; for (int a = 0; a < 3; ++a) for (int b = 0; b < 3; ++b) m(a, b) = num(what); return m; }
  void word(const std::string &expected)
  {
    std::string tok;
    if (!(is_ >> tok) || tok != expected)
      fail("expected '" + expected + "', found '" + tok + "'");
  }
  [[noreturn]] void fail(const std::string &msg) const
  {
    throw InputError("cell file '" + file_ + "': " + msg);
  }

private:
  std::istream &is_;
  std::string   file_;
};
} // namespace

std::string PeriodicCell::serialize() const
{
  std::ostringstream os;
  os << std::hexfloat;
  os << magic << ' ' << version << '\n';
  const Material &m = material;
  os << "material " << m.density << ' ' << m.normal_stiffness << ' ' << m.damping_ratio << ' '
     << m.friction << ' ' << static_cast<int>(m.tangential_law) << ' ' << m.tangential_stiffness
     << ' ' << m.tangential_viscosity << ' ' << int(m.capillary) << ' ' << m.surface_tension << ' '
     << m.contact_angle << ' ' << m.water_density << '\n';
  os << "cell";
  put(os, h);
  put(os, L);
  put(os, strain);
  os << ' ' << time << ' ' << step_count << ' ' << dt << ' ' << local_damping << ' ' << skin_factor
     << ' ' << int(kinetic_stress) << '\n';
  os << "build";
  put(os, h_at_build_);
  os << ' ' << max_disp2_ << ' ' << range_ << ' ' << skin_ << ' ' << r_max_ << '\n';
  os << "measures";
  put(os, stress_contact_);
  put(os, stress_capillary_);
  put(os, stress_kinetic_);
  for (double k : stiffness_)
    os << ' ' << k;
  os << ' ' << sum_contact_force_ << ' ' << n_contacts_ << ' ' << n_bridges_ << ' ' << n_sliding_
     << ' ' << n_rebuilds_ << '\n';
  os << "water " << water.total << ' ' << water.free << ' ' << water.share << ' ' << water.content
     << ' ' << water.formed << ' ' << water.ruptured << '\n';
  os << "grains " << grains.size() << '\n';
  for (std::size_t i = 0; i < grains.size(); ++i)
    {
      os << grains.r[i] << ' ' << grains.m[i];
      put(os, grains.x[i]);
      put(os, grains.v[i]);
      put(os, grains.w[i]);
      put(os, x_at_build_[i]);
      os << '\n';
    }
  os << "pairs " << pairs_.size() << ' ' << int(material.capillary) << '\n';
  for (std::size_t p = 0; p < pairs_.size(); ++p)
    {
      const Pair &P = pairs_[p];
      os << P.i << ' ' << P.j << ' ' << int(P.shift) << ' ' << int(P.state) << ' ' << P.gamma_n;
      put(os, P.u_t);
      if (material.capillary)
        os << ' ' << bridges_[p].volume;
      os << '\n';
    }
  os << "end\n";
  return os.str();
}

void PeriodicCell::save(const std::string &filename) const
{
  write_file_atomically(filename, serialize());
}

void PeriodicCell::load(const std::string &filename)
{
  std::ifstream file(filename);
  if (!file)
    throw InputError("cell file '" + filename + "' cannot be opened");
  std::ostringstream content;
  content << file.rdbuf();
  deserialize(content.str(), filename);
}

void PeriodicCell::deserialize(const std::string &text, const std::string &filename)
{
  std::istringstream is(text);
  Reader rd(is, filename);
  std::string head;
  if (!(is >> head) || head != magic)
    rd.fail("not a Meniscus cell file (first word '" + head + "', expected '" + magic + "')");
  const long ver = rd.integer("format version", 0, 1000000);
  if (ver != version)
    rd.fail("format version " + std::to_string(ver) + " is not supported (this build reads version " +
            std::to_string(version) + ")");
  rd.word("material");
  Material m;
  m.density              = rd.num("density");
  m.normal_stiffness     = rd.num("normal stiffness");
  m.damping_ratio        = rd.num("damping ratio");
  m.friction             = rd.num("friction");
  m.tangential_law       = static_cast<TangentialLaw>(rd.integer("tangential law", 0, 1));
  m.tangential_stiffness = rd.num("tangential stiffness");
  m.tangential_viscosity = rd.num("tangential viscosity");
  m.capillary            = rd.integer("capillary flag", 0, 1);
  m.surface_tension      = rd.num("surface tension");
  m.contact_angle        = rd.num("contact angle");
  m.water_density        = rd.num("water density");
  rd.word("cell");
  PeriodicCell c;
  c.material      = m;
  c.h             = rd.mat("cell matrix");
  c.L             = rd.mat("velocity gradient");
  c.strain        = rd.mat("strain");
  c.time          = rd.num("time");
  c.step_count    = rd.integer("step count", 0, std::numeric_limits<long>::max());
  c.dt            = rd.num("time step");
  c.local_damping = rd.num("local damping");
  c.skin_factor   = rd.num("skin factor");
  c.kinetic_stress = rd.integer("kinetic flag", 0, 1);
  if (!(c.h.determinant() != 0.0) || !std::isfinite(c.h.determinant()))
    rd.fail("cell matrix is singular or not finite");
  rd.word("build");
  c.h_at_build_ = rd.mat("build cell matrix");
  c.max_disp2_  = rd.num("displacement record");
  c.range_      = rd.num("interaction range");
  c.skin_       = rd.num("skin");
  c.r_max_      = rd.num("largest radius");
  rd.word("measures");
  c.stress_contact_   = rd.mat("contact stress");
  c.stress_capillary_ = rd.mat("capillary stress");
  c.stress_kinetic_   = rd.mat("kinetic stress");
  for (double &k : c.stiffness_)
    k = rd.num("contact stiffness");
  c.sum_contact_force_ = rd.num("sum of contact forces");
  c.n_contacts_ = rd.integer("number of contacts", 0, std::numeric_limits<long>::max());
  c.n_bridges_  = rd.integer("number of bridges", 0, std::numeric_limits<long>::max());
  c.n_sliding_  = rd.integer("number of sliding contacts", 0, std::numeric_limits<long>::max());
  c.n_rebuilds_ = rd.integer("number of rebuilds", 0, std::numeric_limits<long>::max());
  rd.word("water");
  c.water.total    = rd.num("total water");
  c.water.free     = rd.num("free water");
  c.water.share    = rd.num("water share");
  c.water.content  = rd.num("water content");
  c.water.formed   = rd.integer("bridges formed", 0, std::numeric_limits<long>::max());
  c.water.ruptured = rd.integer("bridges ruptured", 0, std::numeric_limits<long>::max());
  rd.word("grains");
  const long n = rd.integer("number of grains", 2, 100000000);
  c.x_at_build_.resize(n);
  for (long i = 0; i < n; ++i)
    {
      const double r    = rd.num("radius");
      const double mass = rd.num("mass");
      if (!(r > 0.0) || !(mass > 0.0))
        rd.fail("grain " + std::to_string(i) + ": radius and mass must be positive");
      c.grains.add(Vec3::Zero(), r, 1.0);
      c.grains.m[i] = mass;
      c.grains.inv_m[i] = 1.0 / mass;
      c.grains.inv_inertia[i] = 1.0 / (0.4 * mass * r * r);
      c.grains.x[i] = rd.vec("position");
      c.grains.v[i] = rd.vec("velocity");
      c.grains.w[i] = rd.vec("angular velocity");
      c.x_at_build_[i] = rd.vec("displacement since build");
    }
  rd.word("pairs");
  const long np  = rd.integer("number of pairs", 0, 1000000000);
  const long wet = rd.integer("bridge flag", 0, 1);
  c.pairs_.resize(np);
  if (wet)
    c.bridges_.resize(np);
  for (long p = 0; p < np; ++p)
    {
      Pair &P  = c.pairs_[p];
      P.i      = rd.integer("pair grain i", 0, n - 1);
      P.j      = rd.integer("pair grain j", 0, n - 1);
      P.shift  = rd.integer("pair image shift", 0, 26);
      P.state  = rd.integer("pair state", 0, 7);
      P.gamma_n = rd.num("pair damping");
      P.u_t    = rd.vec("pair tangential spring");
      if (wet)
        {
          c.bridges_[p].volume = rd.num("bridge volume");
          if (P.state & Pair::has_bridge)
            c.refresh_bridge(p);
        }
    }
  rd.word("end");
  *this = std::move(c);
}

} // namespace meniscus::dem
