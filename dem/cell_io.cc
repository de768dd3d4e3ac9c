// Exact save and load of a periodic cell (format documented in doc/formats.md).
// Every floating-point number is written as a hexadecimal float, so that loading and
// continuing reproduces the uninterrupted run bit for bit: the neighbour list is stored in its
// order with its histories, together with the displacement record that decides the next rebuild.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <type_traits>

#include "dem/cell.h"
#include "dem/io.h"

namespace meniscus::dem
{
namespace
{
constexpr const char *magic   = "meniscus-cell";
constexpr int         version = 2; // 2: the water rule (a version 1 file has the free-water rule)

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
  Reader(std::istream &is, const std::string &text, const std::string &file) : is_(is), text_(text), file_(file) {}
  double num(const char *what)
  {
    std::string tok;
    mark();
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
        fail(std::string("cannot read ") + what + " from '" + shown(tok) + "' (allowed: a finite number)");
      }
    return 0.0;
  }
  long integer(const char *what, long lo, long hi)
  {
    // Counters are written as decimal integers; above 2^53 a double no longer holds every
    // integer, and converting a value beyond the range of long is undefined: refuse both.
    constexpr long exact = 1L << 53;
    hi = std::min(hi, exact);
    lo = std::max(lo, -exact);
    const double v = num(what);
    if (v != std::floor(v) || v < double(lo) || v > double(hi))
      fail(std::string(what) + " = " + std::to_string(v) + " is not an integer in [" +
           std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<long>(v);
  }
  Vec3 vec(const char *what) { Vec3 v; for (int k = 0; k < 3; ++k) v[k] = num(what); return v; }
  Mat3 mat(const char *what) { Mat3 m; for (int a = 0; a < 3; ++a) for (int b = 0; b < 3; ++b) m(a, b) = num(what); return m; }
  void word(const std::string &expected)
  {
    std::string tok;
    mark();
    if (!(is_ >> tok) || tok != expected)
      fail("expected '" + expected + "', found '" + shown(tok) + "'" + (tok.empty() ? " (end of file: truncated?)" : ""));
  }
  /// A number that must lie in [lo, hi] (physically meaningful values only).
  double num_in(const char *what, double lo, double hi, const char *allowed)
  {
    const double v = num(what);
    if (!(v >= lo && v <= hi))
      fail(std::string(what) + " = " + to_string(v) + " is not allowed (" + allowed + ")");
    return v;
  }
  /// True when only blanks are left.
  bool at_end()
  {
    std::string tok;
    return !(is_ >> tok);
  }
  /// Remembers where the next token starts, for the line number of a message.
  void mark()
  {
    const auto p = is_.tellg();
    pos_ = p < 0 ? text_.size() : static_cast<std::size_t>(p);
  }
  [[noreturn]] void fail(const std::string &msg) const
  {
    std::size_t at = std::min(text_.find_first_not_of(" \t\r\n", pos_), text_.size());
    const long line = 1 + std::count(text_.begin(), text_.begin() + static_cast<long>(at), '\n');
    throw InputError("cell file '" + file_ + "', line " + std::to_string(line) + ": " + msg);
  }
  /// A token as it may appear in a message: at most 40 characters, control bytes as '?'.
  static std::string shown(const std::string &tok)
  {
    std::string out = tok.size() > 40 ? tok.substr(0, 40) + "..." : tok;
    for (char &ch : out)
      if (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) >= 0x7f)
        ch = '?';
    return out;
  }
  static std::string to_string(double v)
  {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
  }

private:
  std::istream      &is_;
  const std::string &text_;
  std::string        file_;
  std::size_t        pos_ = 0;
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
     << ' ' << water.formed << ' ' << water.ruptured << ' ' << static_cast<int>(water.rule) << '\n';
  os << "grains " << grains.size() << '\n';
  for (std::size_t i = 0; i < grains.size(); ++i)
    {
      os << grains.r[i] << ' ' << grains.m[i];
      put(os, grains.x[i]);
      put(os, grains.v[i]);
      put(os, grains.w[i]);
      // A cell that was never initialised has no displacement record yet: zero is exact.
      put(os, i < x_at_build_.size() ? x_at_build_[i] : Vec3::Zero().eval());
      os << '\n';
    }
  os << "pairs " << pairs_.size() << ' ' << int(material.capillary) << '\n';
  for (std::size_t p = 0; p < pairs_.size(); ++p)
    {
      const Pair &P = pairs_[p];
      os << P.i << ' ' << P.j << ' ' << int(P.shift) << ' ' << int(P.state) << ' ' << P.gamma_n;
      put(os, P.u_t);
      if (material.capillary)
        os << ' ' << (p < bridges_.size() ? bridges_[p].volume : 0.0);
      os << '\n';
    }
  os << "end\n";
  return os.str();
}

namespace
{
/// Values whose bytes are the value: trivially copyable types and those built of fixed-size
/// Eigen objects (their coefficients are stored inline; Eigen only declares its own copy
/// constructor, which is why they are not formally trivially copyable).
template <typename T>
constexpr bool byte_copyable = std::is_trivially_copyable_v<T> ||
                               (std::is_standard_layout_v<T> && std::is_trivially_destructible_v<T>);

/// Appends the bytes of byte-copyable values (PeriodicCell::pack).
class ImageWriter
{
public:
  explicit ImageWriter(std::vector<char> &buffer)
    : buffer_(buffer)
  {}
  template <typename... T>
  void put(const T &...values)
  {
    (put_one(values), ...);
  }
  template <typename T>
  void put_all(const std::vector<T> &values)
  {
    static_assert(byte_copyable<T>);
    put(static_cast<std::uint64_t>(values.size()));
    const char *p = reinterpret_cast<const char *>(values.data());
    buffer_.insert(buffer_.end(), p, p + values.size() * sizeof(T));
  }

private:
  template <typename T>
  void put_one(const T &value)
  {
    static_assert(byte_copyable<T>);
    const char *p = reinterpret_cast<const char *>(&value);
    buffer_.insert(buffer_.end(), p, p + sizeof(T));
  }
  std::vector<char> &buffer_;
};

/// Reads what ImageWriter wrote, in the same order.
class ImageReader
{
public:
  ImageReader(const std::vector<char> &buffer, std::size_t &position)
    : buffer_(buffer)
    , position_(position)
  {
    if (position_ > buffer_.size())
      throw InputError("cell image: starts past the end of its buffer");
  }
  std::size_t remaining() const { return buffer_.size() - position_; }
  template <typename T>
  T get()
  {
    static_assert(byte_copyable<T>);
    T value;
    take(reinterpret_cast<char *>(&value), sizeof(T));
    return value;
  }
  /// Reads into each field in turn.
  template <typename... T>
  void read(T &...fields)
  {
    ((fields = get<T>()), ...);
  }
  template <typename T>
  void get_all(std::vector<T> &values)
  {
    const auto n = get<std::uint64_t>();
    if (n > (buffer_.size() - position_) / sizeof(T))
      throw InputError("cell image: truncated (declares " + std::to_string(n) + " entries)");
    values.resize(n);
    take(reinterpret_cast<char *>(values.data()), n * sizeof(T));
  }

private:
  void take(char *to, std::size_t bytes)
  {
    if (bytes > buffer_.size() - position_)
      throw InputError("cell image: truncated");
    std::copy(buffer_.begin() + position_, buffer_.begin() + position_ + bytes, to);
    position_ += bytes;
  }
  const std::vector<char> &buffer_;
  std::size_t             &position_;
};
} // namespace

// The fields, and the order, of serialize(); what deserialize() derives, unpack() derives the
// same way (test PeriodicCell.BinaryImageIsTheTextState compares the two).
void PeriodicCell::pack(std::vector<char> &buffer) const
{
  ImageWriter w(buffer);
  // Structs field by field: their padding bytes would make the images differ from run to run.
  const Material &m = material;
  w.put(m.density, m.normal_stiffness, m.damping_ratio, m.friction, m.tangential_law, m.tangential_stiffness,
        m.tangential_viscosity, m.capillary, m.surface_tension, m.contact_angle, m.water_density);
  w.put(h, L, strain, time, step_count, dt, local_damping, skin_factor, kinetic_stress);
  w.put(h_at_build_, max_disp2_, range_, skin_, r_max_);
  w.put(stress_contact_, stress_capillary_, stress_kinetic_, stiffness_, sum_contact_force_, n_contacts_, n_bridges_,
        n_sliding_, n_rebuilds_);
  w.put(water.total, water.free, water.share, water.content, water.formed, water.ruptured, water.rule);
  w.put_all(grains.r);
  w.put_all(grains.m);
  w.put_all(grains.x);
  w.put_all(grains.v);
  w.put_all(grains.w);
  // A cell that was never initialised has no displacement record yet: zero is exact.
  std::vector<Vec3> moved(grains.size(), Vec3::Zero());
  std::copy_n(x_at_build_.begin(), std::min(x_at_build_.size(), moved.size()), moved.begin());
  w.put_all(moved);
  w.put(static_cast<std::uint64_t>(pairs_.size()));
  for (const Pair &P : pairs_)
    w.put(P.i, P.j, P.shift, P.state, P.gamma_n, P.u_t);
  if (material.capillary)
    {
      std::vector<double> volume(pairs_.size(), 0.0);
      for (std::size_t p = 0; p < std::min(bridges_.size(), volume.size()); ++p)
        volume[p] = bridges_[p].volume;
      w.put_all(volume);
    }
}

void PeriodicCell::unpack(const std::vector<char> &buffer, std::size_t &position)
{
  ImageReader rd(buffer, position);
  PeriodicCell c;
  Material &m = c.material;
  rd.read(m.density, m.normal_stiffness, m.damping_ratio, m.friction, m.tangential_law, m.tangential_stiffness,
          m.tangential_viscosity, m.capillary, m.surface_tension, m.contact_angle, m.water_density);
  rd.read(c.h, c.L, c.strain, c.time, c.step_count, c.dt, c.local_damping, c.skin_factor, c.kinetic_stress);
  rd.read(c.h_at_build_, c.max_disp2_, c.range_, c.skin_, c.r_max_);
  rd.read(c.stress_contact_, c.stress_capillary_, c.stress_kinetic_, c.stiffness_, c.sum_contact_force_,
          c.n_contacts_, c.n_bridges_, c.n_sliding_, c.n_rebuilds_);
  rd.read(c.water.total, c.water.free, c.water.share, c.water.content, c.water.formed, c.water.ruptured,
          c.water.rule);
  std::vector<double> r, mass;
  rd.get_all(r);
  rd.get_all(mass);
  if (mass.size() != r.size())
    throw InputError("cell image: " + std::to_string(r.size()) + " radii but " + std::to_string(mass.size()) + " masses");
  // As deserialize() makes the grains: the inverse mass and inertia from the stored mass.
  for (std::size_t i = 0; i < r.size(); ++i)
    {
      c.grains.add(Vec3::Zero(), r[i], 1.0);
      c.grains.m[i]           = mass[i];
      c.grains.inv_m[i]       = 1.0 / mass[i];
      c.grains.inv_inertia[i] = 1.0 / (0.4 * mass[i] * r[i] * r[i]);
    }
  for (auto *field : {&c.grains.x, &c.grains.v, &c.grains.w, &c.x_at_build_})
    {
      rd.get_all(*field);
      if (field->size() != r.size())
        throw InputError("cell image: a per-grain field of " + std::to_string(field->size()) + " entries for " +
                         std::to_string(r.size()) + " grains");
    }
  const auto n_pairs = rd.get<std::uint64_t>();
  // A count the rest of the buffer cannot hold is refused before allocating.
  constexpr std::size_t pair_bytes = 2 * sizeof(std::int32_t) + 2 * sizeof(std::uint8_t) + sizeof(double) + sizeof(Vec3);
  if (n_pairs > rd.remaining() / pair_bytes)
    throw InputError("cell image: truncated (declares " + std::to_string(n_pairs) + " pairs)");
  c.pairs_.resize(n_pairs);
  for (Pair &P : c.pairs_)
    rd.read(P.i, P.j, P.shift, P.state, P.gamma_n, P.u_t);
  if (c.material.capillary)
    {
      std::vector<double> volume;
      rd.get_all(volume);
      if (volume.size() != c.pairs_.size())
        throw InputError("cell image: " + std::to_string(volume.size()) + " bridge volumes for " +
                         std::to_string(c.pairs_.size()) + " pairs");
      c.bridges_.resize(volume.size());
      for (std::size_t p = 0; p < volume.size(); ++p)
        {
          c.bridges_[p].volume = volume[p];
          if (c.pairs_[p].state & Pair::has_bridge)
            c.refresh_bridge(p);
        }
    }
  *this = std::move(c);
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
  Reader rd(is, text, filename);
  std::string head;
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    rd.fail("the file is empty (expected a cell state starting with '" + std::string(magic) + " " +
            std::to_string(version) + "')");
  if (!(is >> head) || head != magic)
    rd.fail("not a Meniscus cell file (first word '" + Reader::shown(head) + "', expected '" + magic + "')");
  const long ver = rd.integer("format version", 0, 1000000);
  if (ver != version && ver != 1)
    rd.fail("format version " + std::to_string(ver) + " is not supported (this build reads version " +
            std::to_string(version) + ")");
  rd.word("material");
  Material m;
  // The same ranges as the parameter files (coupling/app/dem_parameters.cc): a value no
  // parameter file can produce is a damaged file, not a state to continue from.
  constexpr double huge = std::numeric_limits<double>::max();
  m.density              = rd.num_in("density", std::numeric_limits<double>::min(), huge, "> 0 kg/m^3");
  m.normal_stiffness     = rd.num_in("normal stiffness", std::numeric_limits<double>::min(), huge, "> 0 N/m");
  m.damping_ratio        = rd.num_in("damping ratio", 0.0, 1.0, "0 to 1");
  m.friction             = rd.num_in("friction", 0.0, huge, ">= 0");
  m.tangential_law       = static_cast<TangentialLaw>(rd.integer("tangential law", 0, 1));
  m.tangential_stiffness = rd.num_in("tangential stiffness", 0.0, huge, ">= 0 N/m");
  m.tangential_viscosity = rd.num_in("tangential viscosity", 0.0, huge, ">= 0 N s/m");
  m.capillary            = rd.integer("capillary flag", 0, 1);
  m.surface_tension      = rd.num_in("surface tension", 0.0, huge, ">= 0 N/m");
  m.contact_angle        = rd.num_in("contact angle", 0.0, 0.5 * law::pi, "0 to pi/2 rad");
  m.water_density        = rd.num_in("water density", std::numeric_limits<double>::min(), huge, "> 0 kg/m^3");
  rd.word("cell");
  PeriodicCell c;
  c.material      = m;
  c.h             = rd.mat("cell matrix");
  c.L             = rd.mat("velocity gradient");
  c.strain        = rd.mat("strain");
  c.time          = rd.num("time");
  c.step_count    = rd.integer("step count", 0, std::numeric_limits<long>::max());
  c.dt            = rd.num_in("time step", std::numeric_limits<double>::min(), huge, "> 0 s");
  c.local_damping = rd.num_in("local damping", 0.0, 0.99, "0 to 0.99");
  c.skin_factor   = rd.num_in("skin factor", 0.0, 2.0, "0 to 2");
  c.kinetic_stress = rd.integer("kinetic flag", 0, 1);
  // A singular or overflowing lattice cannot be inverted; its reciprocal is used by every search.
  // The inverse is stored before the test: `a.inverse().allFinite()` as one expression can
  // return false for a plain diagonal matrix (GCC 12, Eigen 3.4, -march=native).
  auto invertible = [](const Mat3 &a) {
    const double det = a.determinant();
    const Mat3   inv = a.inverse();
    return det != 0.0 && std::isfinite(det) && inv.allFinite();
  };
  if (!invertible(c.h))
    rd.fail("cell matrix is singular or not finite");
  rd.word("build");
  c.h_at_build_ = rd.mat("build cell matrix");
  if (!invertible(c.h_at_build_))
    rd.fail("build cell matrix is singular or not finite");
  c.max_disp2_  = rd.num_in("displacement record", 0.0, huge, ">= 0 m^2");
  c.range_      = rd.num_in("interaction range", 0.0, huge, ">= 0 m");
  c.skin_       = rd.num_in("skin", 0.0, huge, ">= 0 m");
  c.r_max_      = rd.num_in("largest radius", 0.0, huge, ">= 0 m");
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
  c.water.total    = rd.num_in("total water", 0.0, huge, ">= 0 m^3");
  // Negative (an overdraft) only under the redistribution rule, checked below.
  c.water.free     = rd.num_in("free water", -huge, huge, "a volume in m^3");
  c.water.share    = rd.num_in("water share", 0.0, huge, ">= 0 m^3/m");
  c.water.content  = rd.num_in("water content", 0.0, 1.0, "0 to 1");
  c.water.formed   = rd.integer("bridges formed", 0, std::numeric_limits<long>::max());
  c.water.ruptured = rd.integer("bridges ruptured", 0, std::numeric_limits<long>::max());
  c.water.rule     = ver >= 2 ? static_cast<WaterRule>(rd.integer("water rule", 0, 2)) : WaterRule::free_water;
  if (c.water.free < 0.0 && c.water.rule == WaterRule::free_water)
    rd.fail("free water = " + std::to_string(c.water.free) +
            " m^3 is not allowed under the free-water rule: it must be >= 0");
  rd.word("grains");
  // Each grain line holds 17 numbers (at least 34 characters), each pair line 8 or 9: a count
  // the rest of the text cannot hold is a damaged header, refused before anything is allocated.
  const long n = rd.integer("number of grains", 2, 100000000);
  if (static_cast<std::size_t>(n) > text.size() / 34)
    rd.fail("declares " + std::to_string(n) + " grains, more than the file can hold (truncated?)");
  c.x_at_build_.resize(n);
  const Mat3 hinv = c.h.inverse();
  for (long i = 0; i < n; ++i)
    {
      const double r    = rd.num("radius");
      const double mass = rd.num("mass");
      if (!(r > 0.0) || !(mass > 0.0))
        rd.fail("grain " + std::to_string(i) + ": radius " + Reader::to_string(r) + " m and mass " +
                Reader::to_string(mass) + " kg must be positive");
      c.grains.add(Vec3::Zero(), r, 1.0);
      c.grains.m[i] = mass;
      c.grains.inv_m[i] = 1.0 / mass;
      c.grains.inv_inertia[i] = 1.0 / (0.4 * mass * r * r);
      if (!std::isfinite(c.grains.inv_m[i]) || !std::isfinite(c.grains.inv_inertia[i]) ||
          !(c.grains.inv_inertia[i] > 0.0))
        rd.fail("grain " + std::to_string(i) + ": radius " + Reader::to_string(r) + " m and mass " +
                Reader::to_string(mass) + " kg give no finite inverse mass and inertia");
      c.grains.x[i] = rd.vec("position");
      // Positions are wrapped into the cell at every rebuild and move less than a skin between
      // two: far outside it (reduced coordinate beyond [-1, 2]) is a damaged file.
      const Vec3 s = hinv * c.grains.x[i];
      if (!(s.minCoeff() >= -1.0 && s.maxCoeff() <= 2.0))
        rd.fail("grain " + std::to_string(i) + ": position (" + Reader::to_string(c.grains.x[i][0]) + ", " +
                Reader::to_string(c.grains.x[i][1]) + ", " + Reader::to_string(c.grains.x[i][2]) +
                ") m lies far outside the cell (allowed: reduced coordinates in [-1, 2])");
      c.grains.v[i] = rd.vec("velocity");
      c.grains.w[i] = rd.vec("angular velocity");
      c.x_at_build_[i] = rd.vec("displacement since build");
    }
  {
    // A cell more than a million largest diameters high is not a packing, and its search bin
    // count would overflow an int (found by fuzz/fuzz_cell_state).
    double r_max = 0.0;
    for (double r : c.grains.r)
      r_max = std::max(r_max, r);
    const double vol = std::abs(c.h.determinant());
    for (int k = 0; k < 3; ++k)
      {
        const double height = vol / c.h.col((k + 1) % 3).cross(c.h.col((k + 2) % 3)).norm();
        if (!(height <= 1e6 * 2.0 * r_max))
          rd.fail("the cell is " + Reader::to_string(height) + " m high along lattice vector " + std::to_string(k) +
                  ", more than 1e6 times the largest diameter " + Reader::to_string(2.0 * r_max) + " m");
      }
  }
  rd.word("pairs");
  const long np  = rd.integer("number of pairs", 0, 1000000000);
  const long wet = rd.integer("bridge flag", 0, 1);
  if (static_cast<std::size_t>(np) > text.size() / 16)
    rd.fail("declares " + std::to_string(np) + " pairs, more than the file can hold (truncated?)");
  // The force kernel of a wet scene reads one bridge per pair: the flags must agree.
  if (wet != long(m.capillary))
    rd.fail("bridge flag " + std::to_string(wet) + " contradicts the capillary flag " +
            std::to_string(int(m.capillary)) + " of the material line");
  c.pairs_.resize(np);
  if (wet)
    c.bridges_.resize(np);
  for (long p = 0; p < np; ++p)
    {
      Pair &P  = c.pairs_[p];
      P.i      = rd.integer("pair grain i", 0, n - 1);
      P.j      = rd.integer("pair grain j", 0, n - 1);
      if (P.i >= P.j) // the list holds each pair once, i < j
        rd.fail("pair " + std::to_string(p) + ": grains " + std::to_string(P.i) + ", " + std::to_string(P.j) +
                " (allowed: i < j)");
      P.shift  = rd.integer("pair image shift", 0, 26);
      P.state  = rd.integer("pair state", 0, 7);
      P.gamma_n = rd.num_in("pair damping", 0.0, huge, ">= 0 N s/m");
      P.u_t    = rd.vec("pair tangential spring");
      if (wet)
        {
          c.bridges_[p].volume = rd.num_in("bridge volume", 0.0, huge, ">= 0 m^3");
          if (P.state & Pair::has_bridge)
            {
              if (!(c.bridges_[p].volume > 0.0))
                rd.fail("pair " + std::to_string(p) + " has a bridge of volume 0 (allowed: > 0 m^3)");
              c.refresh_bridge(p);
            }
        }
      else if (P.state & Pair::has_bridge)
        rd.fail("pair " + std::to_string(p) + " has a bridge in a dry cell");
    }
  rd.word("end");
  if (!rd.at_end())
    rd.fail("unexpected text after 'end' (two files concatenated?)");
  *this = std::move(c);
}

} // namespace meniscus::dem
