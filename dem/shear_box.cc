#include "dem/shear_box.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>

#include "dem/io.h"
#include "dem/packing.h"
#include "dem/stepping.h"

namespace meniscus::dem
{
namespace
{
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0)
{
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::uint64_t key_of(std::uint64_t a, std::uint64_t b) { return (a << 32) | b; }

/// Closest point of a wall to a grain centre. Returns false when the grain is behind the wall
/// or projects beyond a non-owned end; otherwise the unit normal from the wall to the centre
/// and the centre-to-wall distance (the gap is distance - R).
bool wall_geometry(const BoxWall &w, const Vec3 &x, Vec3 &normal, double &distance)
{
  const double ax = w.p1.x() - w.p0.x(), az = w.p1.z() - w.p0.z();
  const double cx = x.x() - w.p0.x(), cz = x.z() - w.p0.z();
  if (cx * w.normal.x() + cz * w.normal.z() <= 0.0)
    return false;
  double t = (cx * ax + cz * az) / (ax * ax + az * az);
  if (t < 0.0)
    {
      if (!w.owns_end0)
        return false;
      t = 0.0;
    }
  else if (t > 1.0)
    {
      if (!w.owns_end1)
        return false;
      t = 1.0;
    }
  const double dx = cx - t * ax, dz = cz - t * az;
  distance = std::sqrt(dx * dx + dz * dz);
  if (!(distance > 0.0))
    return false;
  normal = Vec3(dx / distance, 0.0, dz / distance);
  return true;
}

/// Distance from a centre to the closed segment (ends always clamped), for candidate lists.
double segment_distance(const BoxWall &w, const Vec3 &x)
{
  const double ax = w.p1.x() - w.p0.x(), az = w.p1.z() - w.p0.z();
  const double cx = x.x() - w.p0.x(), cz = x.z() - w.p0.z();
  const double t  = std::clamp((cx * ax + cz * az) / (ax * ax + az * az), 0.0, 1.0);
  return std::hypot(cx - t * ax, cz - t * az);
}
} // namespace

void ShearBox::set_time_step_factor(double factor)
{
  if (!(factor > 0.0) || factor > 0.5)
    throw InputError("time step factor = " + std::to_string(factor) +
                     " is not allowed: it must lie in (0, 0.5] (dt = factor sqrt(m_min/k_n))");
  if (grains.size() == 0)
    throw InputError("time step factor: the box has no grains yet");
  const double m_min = grains.min_mass();
  const double new_dt = factor * std::sqrt(m_min / material.normal_stiffness);
  check_viscous_time_step(material, new_dt, m_min, factor);
  dt = new_dt;
}

std::vector<BoxWall> ShearBox::walls() const
{
  const double u = displacement, L = length, h = split;
  const double top = plate_z + length; // frames reach above the plate
  std::vector<BoxWall> w(8);
  auto set = [&](int k, Vec3 a, Vec3 b, Vec3 n, BoxWall::Group g, bool e0, bool e1) {
    w[k].p0 = a, w[k].p1 = b, w[k].normal = n, w[k].group = g, w[k].owns_end0 = e0, w[k].owns_end1 = e1;
  };
  using G = BoxWall::Group;
  // The flanges own the frames' edges at the shear plane: those are the edges a grain can
  // meet from the gap side once the upper half has moved.
  set(0, Vec3(0, 0, 0), Vec3(L, 0, 0), Vec3::UnitZ(), G::lower, false, false);       // bottom
  set(1, Vec3(0, 0, 0), Vec3(0, 0, h), Vec3::UnitX(), G::lower, false, false);       // lower left
  set(2, Vec3(L, 0, 0), Vec3(L, 0, h), -Vec3::UnitX(), G::lower, false, false);      // lower right
  set(3, Vec3(L, 0, h), Vec3(L + flange, 0, h), Vec3::UnitZ(), G::lower, true, true); // its flange
  set(4, Vec3(u, 0, h), Vec3(u, 0, top), Vec3::UnitX(), G::upper, false, false);     // upper left
  set(5, Vec3(u - flange, 0, h), Vec3(u, 0, h), -Vec3::UnitZ(), G::upper, true, true); // its flange
  set(6, Vec3(L + u, 0, h), Vec3(L + u, 0, top), -Vec3::UnitX(), G::upper, false, false); // upper right
  set(7, Vec3(u, 0, plate_z), Vec3(L + u, 0, plate_z), -Vec3::UnitZ(), G::plate, false, false);
  return w;
}

double ShearBox::solid_volume() const
{
  double v = 0.0;
  for (double r : grains.r)
    v += 4.0 / 3.0 * law::pi * r * r * r;
  return v;
}

double ShearBox::solid_fraction() const { return solid_volume() / (length * width * plate_z); }

double ShearBox::shear_stress() const
{
  double f = 0.0;
  const auto w = walls();
  for (int k = 0; k < 8; ++k)
    if (w[k].group != BoxWall::lower)
      f -= wall_force_[k].x();
  return f / area();
}

double ShearBox::shear_stress_lower() const
{
  double f = 0.0;
  const auto w = walls();
  for (int k = 0; k < 8; ++k)
    if (w[k].group == BoxWall::lower)
      f += wall_force_[k].x();
  return f / area();
}

double ShearBox::weight_above_split() const
{
  double m = 0.0;
  for (std::size_t i = 0; i < grains.size(); ++i)
    if (grains.x[i].z() > split)
      m += grains.m[i];
  return -m * gravity.z();
}

double ShearBox::normal_stress_on_plane() const
{
  // Frames 4 and 6 are the upper faces; the flange (5) touches grains of the lower half only.
  return (wall_force_[plate_index].z() + weight_above_split() + wall_force_[4].z() + wall_force_[6].z()) / area();
}

Vec3 ShearBox::branch(const BoxPair &p) const
{
  Vec3 b = grains.x[p.j] - grains.x[p.i];
  b.y() -= width * std::round(b.y() / width);
  return b;
}

void ShearBox::initialize()
{
  if (grains.size() < 1)
    throw InputError("number of grains = 0 is not allowed: the shear box needs grains");
  r_max_ = *std::max_element(grains.r.begin(), grains.r.end());
  skin_  = skin_factor * mean_diameter(grains);
  if (flange < 0.0)
    throw InputError("flange = " + std::to_string(flange) + " m is not allowed: it must be >= 0");
  if (dt <= 0.0)
    set_time_step_factor(0.1);
  update_range();
  rebuild();
}

void ShearBox::update_range()
{
  range_ = 0.0;
  if (!material.capillary)
    return;
  if (water.share > 0.0)
    range_ = (1.0 + 0.5 * material.contact_angle) * std::cbrt(water.share * 2.0 * r_max_);
  for (const auto &p : pairs_)
    if (p.state & Pair::has_bridge)
      range_ = std::max(range_, p.bridge.law.rupture_distance);
}

bool ShearBox::needs_rebuild() const
{
  // A pair outside the lists was farther than the cut-off by the skin at the last build: it
  // cannot have come into range before grains and walls have eaten that skin between them.
  const double walls_moved = std::abs(displacement - u_at_build_) + std::abs(plate_z - plate_at_build_);
  return 2.0 * std::sqrt(max_disp2_) + walls_moved > 0.9 * skin_;
}

std::pair<double, double> ShearBox::bond_radii(const BoxPair &P) const
{
  const double rj = grains.r[P.j];
  return {P.wall < 0 ? grains.r[P.i] : rj, rj}; // a wall: the grain's mirror image
}

void ShearBox::rebuild()
{
  const std::size_t n = grains.size();
  if (material.capillary && water.rule == WaterRule::redistribute)
    {
      redistribute_water(water, material, [this](auto &&f) {
        for (auto &P : pairs_)
          if (P.state & Pair::has_bridge)
            {
              const auto [ri, rj] = bond_radii(P);
              f(ri + rj, ri, rj, P.bridge);
            }
      });
      update_range();
    }
  for (auto &x : grains.x)
    x.y() -= width * std::floor(x.y() / width);

  std::vector<std::pair<std::uint64_t, std::size_t>> old_keys;
  old_keys.reserve(pairs_.size());
  for (std::size_t p = 0; p < pairs_.size(); ++p)
    if (pairs_[p].state)
      {
        const BoxPair &P = pairs_[p];
        old_keys.emplace_back(P.wall < 0 ? key_of(P.i, P.j) : key_of(n + P.wall, P.j), p);
      }
  std::sort(old_keys.begin(), old_keys.end());
  std::vector<BoxPair> old = std::move(pairs_);
  pairs_.clear();

  // Cell list: non-periodic in x and z (bins over the grains' extent), periodic in y.
  const double cut = 2.0 * r_max_ + range_ + skin_;
  const int    ny  = static_cast<int>(width / cut);
  if (ny < 3)
    throw InputError("box width = " + std::to_string(width) + " m is not allowed: the y period must be at least 3 "
                     "interaction cut-offs (" + std::to_string(3 * cut) + " m: largest diameter + bridge range + skin)");
  Vec3 lo = grains.x[0], hi = grains.x[0];
  for (const auto &x : grains.x)
    lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  const int nx = std::clamp(static_cast<int>((hi.x() - lo.x()) / cut) + 1, 1, 1024);
  const int nz = std::clamp(static_cast<int>((hi.z() - lo.z()) / cut) + 1, 1, 1024);
  const double bx = std::max((hi.x() - lo.x()) / nx, 1e-300), bz = std::max((hi.z() - lo.z()) / nz, 1e-300);
  const double by = width / ny;
  auto bin3 = [&](const Vec3 &x) {
    return std::array<int, 3>{std::clamp(static_cast<int>((x.x() - lo.x()) / bx), 0, nx - 1),
                              std::clamp(static_cast<int>(x.y() / by), 0, ny - 1),
                              std::clamp(static_cast<int>((x.z() - lo.z()) / bz), 0, nz - 1)};
  };
  auto flat = [&](int a, int b, int c) { return (a * ny + b) * nz + c; };
  std::vector<int> start(nx * ny * nz + 1, 0), sorted(n);
  std::vector<std::array<int, 3>> coord(n);
  for (std::size_t i = 0; i < n; ++i)
    {
      coord[i] = bin3(grains.x[i]);
      ++start[flat(coord[i][0], coord[i][1], coord[i][2]) + 1];
    }
  std::partial_sum(start.begin(), start.end(), start.begin());
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      sorted[fill[flat(coord[i][0], coord[i][1], coord[i][2])]++] = static_cast<int>(i);
  }
  const double extra = range_ + skin_;
  const double k_n   = material.normal_stiffness;
  for (std::size_t i = 0; i < n; ++i)
    for (int d0 = -1; d0 <= 1; ++d0)
      {
        const int a = coord[i][0] + d0;
        if (a < 0 || a >= nx)
          continue;
        for (int d1 = -1; d1 <= 1; ++d1)
          {
            const int b = (coord[i][1] + d1 + ny) % ny;
            for (int d2 = -1; d2 <= 1; ++d2)
              {
                const int c = coord[i][2] + d2;
                if (c < 0 || c >= nz)
                  continue;
                const int bin = flat(a, b, c);
                for (int q = start[bin]; q < start[bin + 1]; ++q)
                  {
                    const int j = sorted[q];
                    if (j <= static_cast<int>(i))
                      continue;
                    BoxPair P;
                    P.i = static_cast<std::int32_t>(i);
                    P.j = j;
                    const double lim = grains.r[i] + grains.r[j] + extra;
                    if (branch(P).squaredNorm() >= lim * lim)
                      continue;
                    P.gamma_n = law::normal_damping(material.damping_ratio, grains.m[i], grains.m[j], k_n);
                    pairs_.push_back(P);
                  }
              }
          }
      }
  n_grain_pairs_ = pairs_.size();
  const auto w = walls();
  for (int k = 0; k < 8; ++k)
    for (std::size_t j = 0; j < n; ++j)
      {
        if (segment_distance(w[k], grains.x[j]) >= grains.r[j] + extra)
          continue;
        BoxPair P;
        P.wall = k;
        P.j    = static_cast<std::int32_t>(j);
        // The wall is a partner of infinite mass: m_eff = m_j.
        P.gamma_n = 2.0 * material.damping_ratio * std::sqrt(grains.m[j] * k_n);
        pairs_.push_back(P);
      }

  std::vector<char> taken(old.size(), 0);
  for (auto &P : pairs_)
    {
      const auto key = P.wall < 0 ? key_of(P.i, P.j) : key_of(n + P.wall, P.j);
      auto it = std::lower_bound(old_keys.begin(), old_keys.end(), std::make_pair(key, std::size_t(0)));
      if (it != old_keys.end() && it->first == key)
        {
          const BoxPair &O = old[it->second];
          P.state  = O.state;
          P.u_t    = O.u_t;
          P.bridge = O.bridge;
          taken[it->second] = 1;
        }
    }
  // A bridge left out of the new lists is beyond its rupture distance: its water goes back.
  for (std::size_t p = 0; p < old.size(); ++p)
    if (!taken[p] && (old[p].state & Pair::has_bridge))
      {
        water.free += old[p].bridge.volume;
        ++water.ruptured;
      }
  disp_since_build_.assign(n, Vec3::Zero());
  near_valid_     = false;
  max_disp2_      = 0.0;
  u_at_build_     = displacement;
  plate_at_build_ = plate_z;
  ++n_rebuilds_;
}

bool ShearBox::near_list_expired() const
{
  // A grain pair left out was at least near_margin_ beyond contact; its gap has since shrunk by
  // at most twice the largest motion of a grain. Wall pairs are never left out.
  return near_margin_ != near_margin_fraction * skin_ || 2.0 * near_disp_ > 0.9 * near_margin_;
}

void ShearBox::build_near_list()
{
  check_near_margin_fraction(near_margin_fraction);
  near_margin_ = near_margin_fraction * skin_;
  near_.clear();
  for (std::size_t p = 0; p < pairs_.size(); ++p)
    {
      BoxPair &P = pairs_[p];
      bool keep = P.wall >= 0 || (P.state & Pair::has_bridge);
      if (!keep)
        {
          const double reach = grains.r[P.i] + grains.r[P.j] + near_margin_;
          keep = branch(P).squaredNorm() < reach * reach;
        }
      if (keep)
        near_.push_back(static_cast<std::uint32_t>(p));
      else if (P.state)
        P.state = 0, P.u_t.setZero();
    }
  near_disp_  = 0.0;
  near_valid_ = true;
  ++n_near_builds_;
}

void ShearBox::run(std::int64_t n)
{
  if (pairs_.empty() && n_rebuilds_ == 0)
    initialize();
  for (std::int64_t s = 0; s < n; ++s)
    timed_step(
      times, material, [this] { return needs_rebuild(); }, [this] { rebuild(); },
      [this](auto law, auto wet) { compute_forces<decltype(law)::value, decltype(wet)::value>(); },
      [this] { integrate(); });
}

template <TangentialLaw tangential, bool wet>
void ShearBox::compute_forces()
{
  // Plain scalars and coordinate arrays: with Eigen 3-vectors GCC spills them to the stack and
  // reloads them packed after scalar stores, which stalls on store forwarding at every pair.
  Grains &g = grains;
  const std::size_t n = g.size();
  const double *x = g.x.data()->data(), *v = g.v.data()->data(), *wv = g.w.data()->data();
  const double *r = g.r.data();
  double *f = g.f.data()->data(), *t = g.t.data()->data();
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
      f[3 * i + c] = g.m[i] * gravity[c], t[3 * i + c] = 0.0;
  std::fill(wall_force_.begin(), wall_force_.end(), Vec3::Zero());
  const auto   walls_now = walls();
  const law::Xyz wall_velocity[3] = {{0.0, 0.0, 0.0}, {shear_velocity, 0.0, 0.0}, {shear_velocity, 0.0, plate_vz}};
  const double k_n  = material.normal_stiffness;
  const double k_t  = material.tangential_stiffness;
  const double g_t  = material.tangential_viscosity;
  const double step = dt;
  double sum_f = 0.0;
  std::int64_t n_c = 0, n_wc = 0, n_b = 0, n_wb = 0;

  if (!near_valid_ || near_list_expired())
    build_near_list();
  for (const std::uint32_t p : near_)
    {
      BoxPair &P = pairs_[p];
      const bool is_wall = P.wall >= 0;
      bool bridged = false;
      if constexpr (wet)
        bridged = P.state & Pair::has_bridge;
      law::Xyz nrm, vrel;
      double gap, rsum, li = 0.0, lj, mu;
      const int j = P.j;
      const double *xj = x + 3 * j, *vj = v + 3 * j, *wj = wv + 3 * j;
      if (!is_wall)
        {
          const int     i  = P.i;
          const double *xi = x + 3 * i, *vi = v + 3 * i, *wi = wv + 3 * i;
          const double b0 = xj[0] - xi[0], b2 = xj[2] - xi[2];
          double       b1 = xj[1] - xi[1];
          b1 -= width * std::round(b1 / width); // minimum image along y, as branch()
          const double d2 = b0 * b0 + b1 * b1 + b2 * b2;
          rsum = r[i] + r[j];
          if (d2 >= rsum * rsum && !bridged)
            {
              if (P.state)
                P.state = 0, P.u_t.setZero();
              continue;
            }
          const double d = std::sqrt(d2), inv_d = 1.0 / d;
          nrm  = {b0 * inv_d, b1 * inv_d, b2 * inv_d};
          gap  = d - rsum;
          li   = r[i] + 0.5 * gap;
          lj   = r[j] + 0.5 * gap;
          // v_rel = v_j - v_i - (l_i w_i + l_j w_j) x n
          const double a0 = li * wi[0] + lj * wj[0], a1 = li * wi[1] + lj * wj[1], a2 = li * wi[2] + lj * wj[2];
          vrel = {vj[0] - vi[0] - (a1 * nrm.z - a2 * nrm.y), vj[1] - vi[1] - (a2 * nrm.x - a0 * nrm.z),
                  vj[2] - vi[2] - (a0 * nrm.y - a1 * nrm.x)};
          mu   = material.friction;
        }
      else
        {
          double dist;
          Vec3   wn;
          if (!wall_geometry(walls_now[P.wall], g.x[j], wn, dist) || (dist >= r[j] && !bridged))
            {
              if (bridged)
                {
                  // Lost the wall (behind it or past its end): the bridge cannot survive.
                  water.free += P.bridge.volume;
                  P.bridge.volume = 0.0;
                  ++water.ruptured;
                }
              if (P.state)
                P.state = 0, P.u_t.setZero();
              continue;
            }
          nrm  = law::to_xyz(wn);
          rsum = 2.0 * r[j]; // mirror-image grain, for the water share
          gap  = dist - r[j];
          lj   = r[j] + 0.5 * gap;
          const law::Xyz &vw = wall_velocity[walls_now[P.wall].group];
          const double a0 = lj * wj[0], a1 = lj * wj[1], a2 = lj * wj[2];
          vrel = {vj[0] - vw.x - (a1 * nrm.z - a2 * nrm.y), vj[1] - vw.y - (a2 * nrm.x - a0 * nrm.z),
                  vj[2] - vw.z - (a0 * nrm.y - a1 * nrm.x)};
          mu   = wall_friction;
        }

      double F0 = 0.0, F1 = 0.0, F2 = 0.0; // on j
      if (gap < 0.0)
        {
          const double vn = vrel.x * nrm.x + vrel.y * nrm.y + vrel.z * nrm.z;
          const double fn = law::normal_spring_dashpot(k_n, P.gamma_n, gap, vn);
          const law::Xyz vs{vrel.x - vn * nrm.x, vrel.y - vn * nrm.y, vrel.z - vn * nrm.z};
          law::Xyz ft;
          bool slide;
          if constexpr (tangential == TangentialLaw::cundall_strack)
            {
              law::Xyz u{P.u_t[0], P.u_t[1], P.u_t[2]};
              slide = law::cundall_strack(k_t, mu, fn, nrm, vs, step, u, ft);
              P.u_t = Vec3(u.x, u.y, u.z);
            }
          else
            {
              ft    = law::viscous_coulomb(g_t, mu, fn, vs);
              slide = fn > 0.0 && ft.x * ft.x + ft.y * ft.y + ft.z * ft.z >= (mu * fn) * (mu * fn) * (1.0 - 1e-12);
            }
          P.state = static_cast<std::uint8_t>((P.state & Pair::has_bridge) | Pair::in_contact |
                                              (slide ? Pair::sliding : 0));
          F0 = fn * nrm.x + ft.x, F1 = fn * nrm.y + ft.y, F2 = fn * nrm.z + ft.z;
          // Torques -l (n x f_t) on both grains (the normal force has no moment).
          const double x0 = nrm.y * ft.z - nrm.z * ft.y, x1 = nrm.z * ft.x - nrm.x * ft.z,
                       x2 = nrm.x * ft.y - nrm.y * ft.x;
          double *tj = t + 3 * j;
          tj[0] -= lj * x0, tj[1] -= lj * x1, tj[2] -= lj * x2;
          if (!is_wall)
            {
              double *ti = t + 3 * P.i;
              ti[0] -= li * x0, ti[1] -= li * x1, ti[2] -= li * x2;
            }
          sum_f += fn;
          is_wall ? ++n_wc : ++n_c;
        }
      else
        {
          P.state &= Pair::has_bridge;
          P.u_t.setZero();
        }

      if constexpr (wet)
        {
          const double r1         = is_wall ? r[j] : r[P.i];
          const bool   may_bridge = !is_wall || wall_bridges;
          if (update_bridge(water, material, P.state, P.bridge, gap, rsum, r1, r[j], may_bridge))
            {
              const double fc = law::capillary_force(P.bridge.law, gap);
              F0 += fc * nrm.x, F1 += fc * nrm.y, F2 += fc * nrm.z;
              is_wall ? ++n_wb : ++n_b;
            }
        }
      double *fj = f + 3 * j;
      fj[0] += F0, fj[1] += F1, fj[2] += F2;
      if (is_wall)
        wall_force_[P.wall] -= Vec3(F0, F1, F2);
      else
        {
          double *fi = f + 3 * P.i;
          fi[0] -= F0, fi[1] -= F1, fi[2] -= F2;
        }
    }
  sum_contact_force_ = sum_f;
  n_contacts_ = n_c, n_wall_contacts_ = n_wc, n_bridges_ = n_b, n_wall_bridges_ = n_wb;
}

void ShearBox::integrate()
{
  Grains &g = grains;
  const double alpha = local_damping;
  double max_d2 = max_disp2_;
  for (std::size_t i = 0; i < g.size(); ++i)
    {
      Vec3 f = g.f[i], t = g.t[i];
      if (alpha > 0.0)
        for (int k = 0; k < 3; ++k)
          {
            // Cundall's local damping, for preparation only (not physical).
            f[k] -= g.v[i][k] != 0.0 ? std::copysign(alpha * std::abs(f[k]), g.v[i][k]) : 0.0;
            t[k] -= g.w[i][k] != 0.0 ? std::copysign(alpha * std::abs(t[k]), g.w[i][k]) : 0.0;
          }
      g.v[i] += (dt * g.inv_m[i]) * f;
      g.w[i] += (dt * g.inv_inertia[i]) * t;
      const Vec3 dx = dt * g.v[i];
      g.x[i] += dx;
      disp_since_build_[i] += dx;
      max_d2 = std::max(max_d2, disp_since_build_[i].squaredNorm());
    }
  max_disp2_ = max_d2;
  // A sum of per-step maxima: no grain has moved farther since the near list was drawn. In a
  // loop of its own, so that the position update above compiles as before.
  double max_v2 = 0.0;
  for (const auto &v : g.v)
    max_v2 = std::max(max_v2, v.squaredNorm());
  near_disp_ += dt * std::sqrt(max_v2);
  if (!plate_fixed)
    {
      // Dead weight: M dv/dt = F_grains - W (W includes the plate's own weight).
      plate_vz += dt * (wall_force_[plate_index].z() - plate_load) / plate_mass;
      plate_z += dt * plate_vz;
    }
  else
    plate_vz = 0.0;
  displacement += dt * shear_velocity;
  time += dt;
  ++step_count;
}

double ShearBox::unbalanced_force_ratio() const
{
  const std::int64_t nc = n_contacts_ + n_wall_contacts_;
  if (nc == 0 || sum_contact_force_ <= 0.0)
    return 0.0;
  return grains.mean_net_force() / (sum_contact_force_ / nc);
}

double ShearBox::kinetic_energy() const { return grains.kinetic_energy(); }

double ShearBox::max_grain_speed() const
{
  double v2 = 0.0;
  for (const auto &v : grains.v)
    v2 = std::max(v2, v.squaredNorm());
  return std::sqrt(v2);
}

double ShearBox::water_in_bridges() const
{
  double v = 0.0;
  for (const auto &p : pairs_)
    if (p.state & Pair::has_bridge)
      v += p.bridge.volume;
  return v;
}

void ShearBox::set_water_content(double w)
{
  if (!(w >= 0.0) || !std::isfinite(w))
    throw InputError("water content = " + std::to_string(w) + " is not allowed: it must be >= 0");
  if (pairs_.empty() && n_rebuilds_ == 0)
    initialize();
  // Back to dry, then wet from scratch: the rule is defined on the contacts at wetting.
  for (auto &p : pairs_)
    p.state &= ~Pair::has_bridge;
  water.make_dry();
  material.capillary = w > 0.0;
  if (w > 0.0)
    {
      const auto   walls_now = walls();
      const double total     = w * material.density * solid_volume() / material.water_density;
      auto touching = [&](const BoxPair &P) {
        if (P.wall < 0)
          return branch(P).norm() <= grains.r[P.i] + grains.r[P.j];
        Vec3 nrm;
        double dist;
        return wall_bridges && wall_geometry(walls_now[P.wall], grains.x[P.j], nrm, dist) && dist <= grains.r[P.j];
      };
      // Marks the contacts in `bonded` and returns the sum of their R_i + R_j.
      std::vector<char> bonded;
      auto bond_contacts = [&]() {
        bonded.assign(pairs_.size(), 0);
        double s = 0.0;
        for (std::size_t p = 0; p < pairs_.size(); ++p)
          if ((bonded[p] = touching(pairs_[p])))
            {
              const auto [r1, r2] = bond_radii(pairs_[p]);
              s += r1 + r2;
            }
        return s;
      };
      const double sum = bond_contacts();
      water.total   = total;
      water.content = w;
      water.free    = total;
      water.share   = sum > 0.0 ? total / sum : 0.0;
      if (wetting == WettingReach::rupture_distance && water.share > 0.0)
        {
          // The contacts' share is the largest q of all (any added pair lowers it): list every
          // pair within the reach of that share, then find the fixed point on that list.
          update_range();
          rebuild();
          const double sum_contacts = bond_contacts();
          const double reach        = 1.0 + 0.5 * material.contact_angle;
          struct Apart
          {
            double      gap, rsum;
            std::size_t p;
          };
          std::vector<Apart> apart; // grain pairs not in contact
          for (std::size_t p = 0; p < pairs_.size(); ++p)
            if (!bonded[p] && pairs_[p].wall < 0)
              {
                const double rs = grains.r[pairs_[p].i] + grains.r[pairs_[p].j];
                apart.push_back({branch(pairs_[p]).norm() - rs, rs, p});
              }
          // G(q) = q (sum over the contacts and the pairs within reach(q rsum)^(1/3) of rsum) is
          // non-decreasing in q, and G(share of the contacts) >= V_w: bisect for the largest q
          // with G(q) <= V_w, keep that set, and share V_w over it (a share >= q, so every pair
          // of the set stays within its own rupture distance).
          auto sum_within = [&](double q) {
            double s = sum_contacts;
            for (const Apart &a : apart)
              if (a.gap <= reach * std::cbrt(q * a.rsum))
                s += a.rsum;
            return s;
          };
          double lo = 0.0, hi = water.share;
          for (int it = 0; it < 100 && hi - lo > 1e-14 * hi; ++it)
            {
              const double q = 0.5 * (lo + hi);
              (q * sum_within(q) <= total ? lo : hi) = q;
            }
          water.share = total / sum_within(lo);
          for (const Apart &a : apart)
            bonded[a.p] = a.gap <= reach * std::cbrt(lo * a.rsum);
        }
      for (std::size_t p = 0; p < pairs_.size(); ++p)
        if (water.share > 0.0 && bonded[p])
          {
            BoxPair &P = pairs_[p];
            const auto [r1, r2] = bond_radii(P);
            P.bridge.volume = water.share * (r1 + r2);
            water.free -= P.bridge.volume;
            P.bridge.law = law::soulie_bridge(r1, r2, P.bridge.volume, material.surface_tension,
                                              material.contact_angle);
            P.state |= Pair::has_bridge;
          }
      water.free = std::max(water.free, 0.0); // round-off of the sum
    }
  update_range();
  rebuild();
}

void ShearBox::save_sample(const std::string &path) const
{
  std::ostringstream o;
  o << std::hexfloat;
  o << "meniscus-shear-box-sample 1\n";
  o << length << ' ' << width << ' ' << split << ' ' << flange << ' ' << displacement << ' ' << plate_z
    << ' ' << plate_vz << ' ' << material.density << ' ' << time << '\n';
  o << grains.size() << '\n';
  for (std::size_t i = 0; i < grains.size(); ++i)
    {
      const Vec3 &x = grains.x[i], &v = grains.v[i], &w = grains.w[i];
      o << x[0] << ' ' << x[1] << ' ' << x[2] << ' ' << v[0] << ' ' << v[1] << ' ' << v[2] << ' ' << w[0]
        << ' ' << w[1] << ' ' << w[2] << ' ' << grains.r[i] << '\n';
    }
  io::write_file_atomically(path, o.str());
}

namespace
{
double read_hex(std::istream &in, const std::string &path)
{
  std::string tok;
  if (!(in >> tok))
    throw InputError("sample file = '" + path + "' is truncated");
  char *end = nullptr;
  const double v = std::strtod(tok.c_str(), &end);
  if (end == tok.c_str() || *end != '\0' || !std::isfinite(v))
    throw InputError("sample file = '" + path + "': '" + tok + "' is not a number");
  return v;
}
} // namespace

void ShearBox::load_sample(const std::string &path)
{
  std::ifstream in(path);
  std::string magic;
  int version = 0;
  if (!in || !(in >> magic >> version) || magic != "meniscus-shear-box-sample" || version != 1)
    throw InputError("sample file = '" + path + "' is not a shear-box sample (version 1) written by meniscus");
  length       = read_hex(in, path);
  width        = read_hex(in, path);
  split        = read_hex(in, path);
  flange       = read_hex(in, path);
  displacement = read_hex(in, path);
  plate_z      = read_hex(in, path);
  plate_vz     = read_hex(in, path);
  const double density = read_hex(in, path);
  time         = read_hex(in, path);
  long n = 0;
  if (!(in >> n) || n < 1)
    throw InputError("sample file = '" + path + "': bad number of grains");
  if (density != material.density)
    throw InputError("sample file = '" + path + "' holds grains of density " + std::to_string(density) +
                     " kg/m^3, the material says " + std::to_string(material.density) + " kg/m^3");
  grains = Grains{};
  for (long i = 0; i < n; ++i)
    {
      double q[10];
      for (double &v : q)
        v = read_hex(in, path);
      grains.add(Vec3(q[0], q[1], q[2]), q[9], density);
      grains.v.back() = Vec3(q[3], q[4], q[5]);
      grains.w.back() = Vec3(q[6], q[7], q[8]);
    }
  if (!(length > 0.0 && width > 0.0 && plate_z > 0.0) || !std::isfinite(length * width * plate_z))
    throw InputError("sample file = '" + path + "': the box must have a positive length, width and plate height");
  // The pair loop reads its neighbours from cache when grains near in space are near in
  // memory; a sample written before this numbering (or by deposition) may be in any order.
  grains.sort_spatially(Vec3(length, width, plate_z).asDiagonal());
  pairs_.clear();
  n_rebuilds_ = 0;
  water.make_dry();
  material.capillary = false;
}

namespace
{
BoxMicro micro_of(const ShearBox &box, double z_lo, double z_hi)
{
  const Grains &g = box.grains;
  const double d_max = 2.0 * *std::max_element(g.r.begin(), g.r.end());
  // Away from the frames by one largest diameter, over the overlap of the two halves, where
  // the wall layering does not bias the solid fraction.
  const double x_lo = std::max(0.0, box.displacement) + d_max, x_hi = std::min(box.length, box.length + box.displacement) - d_max;
  std::vector<char> in(g.size(), 0);
  BoxMicro m;
  double vol = 0.0, sd = 0.0, sd3 = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i)
    {
      const Vec3 &x = g.x[i];
      if (x.x() < x_lo || x.x() > x_hi || x.z() < z_lo || x.z() > z_hi)
        continue;
      in[i] = 1;
      ++m.n_grains;
      vol += 4.0 / 3.0 * law::pi * g.r[i] * g.r[i] * g.r[i];
      sd += 2.0 * g.r[i];
      sd3 += 8.0 * g.r[i] * g.r[i] * g.r[i];
    }
  if (m.n_grains == 0)
    return m;
  const double n = static_cast<double>(m.n_grains);
  m.d_mean = sd / n;
  m.s      = m.d_mean * m.d_mean * m.d_mean / (sd3 / n);
  m.solid_fraction = vol / ((x_hi - x_lo) * box.width * (z_hi - z_lo));
  double ends = 0.0, contact_ends = 0.0, kappa = 0.0, force_fraction = 0.0, touching = 0.0;
  std::int64_t nb = 0;
  for (const auto &P : box.pairs())
    {
      if (P.wall >= 0 || !(in[P.i] || in[P.j]))
        continue;
      const double e = in[P.i] + in[P.j];
      if (P.state & Pair::in_contact)
        contact_ends += e;
      if (P.state & Pair::has_bridge)
        {
          ends += e;
          kappa += law::capillary_kappa(P.bridge.law, g.r[P.i], g.r[P.j]);
          const double gap = box.branch(P).norm() - (g.r[P.i] + g.r[P.j]);
          force_fraction += law::capillary_force(P.bridge.law, gap) / law::capillary_force(P.bridge.law, 0.0);
          touching += gap <= 0.0 ? 1.0 : 0.0;
          ++nb;
        }
    }
  m.z = ends / n;
  m.coordination = contact_ends / n;
  m.kappa = nb ? kappa / nb : 0.0;
  m.bond_force_fraction = nb ? force_fraction / nb : 0.0;
  m.bonds_in_contact    = nb ? touching / nb : 0.0;
  m.c_th_over_tan_phi = 3.0 / (2.0 * law::pi) * m.kappa * m.s * m.solid_fraction * m.z / m.d_mean;
  return m;
}
} // namespace

BoxMicro sample_micro(const ShearBox &box)
{
  // phi from the interior, but <D>, s, z over every grain: the sample's own figures.
  const double d_max = 2.0 * *std::max_element(box.grains.r.begin(), box.grains.r.end());
  BoxMicro all = micro_of(box, -1e300, 1e300);
  const BoxMicro inner = micro_of(box, d_max, box.plate_z - d_max);
  const Grains &g = box.grains;
  all.n_grains = static_cast<std::int64_t>(g.size());
  all.d_mean   = mean_diameter(g);
  all.s        = polydispersity_factor(g);
  double ends = 0.0, contact_ends = 0.0;
  for (const auto &P : box.pairs())
    if (P.wall < 0)
      {
        ends += (P.state & Pair::has_bridge) ? 2.0 : 0.0;
        contact_ends += (P.state & Pair::in_contact) ? 2.0 : 0.0;
      }
  all.z              = ends / g.size();
  all.coordination   = contact_ends / g.size();
  all.solid_fraction = inner.solid_fraction;
  all.c_th_over_tan_phi = 3.0 / (2.0 * law::pi) * all.kappa * all.s * all.solid_fraction * all.z / all.d_mean;
  return all;
}

BoxMicro shear_zone_micro(const ShearBox &box, double half_thickness)
{
  return micro_of(box, box.split - half_thickness, box.split + half_thickness);
}

void fill_box_randomly(ShearBox &box, const std::vector<double> &diameters, double height, std::uint64_t seed)
{
  Random rng(seed);
  std::vector<double> d = diameters;
  std::sort(d.begin(), d.end(), std::greater<>());
  const double d_max = d.front();
  const int nx = std::max(1, static_cast<int>(box.length / d_max));
  const int ny = std::max(1, static_cast<int>(box.width / d_max));
  const int nz = std::max(1, static_cast<int>(height / d_max));
  const double bx = box.length / nx, by = box.width / ny, bz = height / nz;
  std::vector<std::vector<int>> bins(nx * ny * nz);
  box.grains = Grains{};
  for (double di : d)
    {
      const double r = 0.5 * di;
      if (2 * r > box.length || 2 * r > height)
        throw RunError("a grain of diameter " + std::to_string(di) + " m does not fit in the box");
      bool placed = false;
      for (int attempt = 0; attempt < 5000 && !placed; ++attempt)
        {
          const Vec3 x(r + rng.uniform() * (box.length - 2 * r), rng.uniform() * box.width,
                       r + rng.uniform() * (height - 2 * r));
          const int ix = std::min(nx - 1, static_cast<int>(x.x() / bx));
          const int iy = std::min(ny - 1, static_cast<int>(x.y() / by));
          const int iz = std::min(nz - 1, static_cast<int>(x.z() / bz));
          bool free = true;
          for (int a = ix - 1; a <= ix + 1 && free; ++a)
            for (int b = iy - 1; b <= iy + 1 && free; ++b)
              for (int c = iz - 1; c <= iz + 1 && free; ++c)
                {
                  if (a < 0 || a >= nx || c < 0 || c >= nz)
                    continue;
                  for (int k : bins[(a * ny + (b + ny) % ny) * nz + c])
                    {
                      Vec3 e = box.grains.x[k] - x;
                      e.y() -= box.width * std::round(e.y() / box.width);
                      const double lim = box.grains.r[k] + r;
                      if (e.squaredNorm() < lim * lim)
                        {
                          free = false;
                          break;
                        }
                    }
                }
          if (free)
            {
              bins[(ix * ny + iy) * nz + iz].push_back(static_cast<int>(box.grains.size()));
              box.grains.add(x, r, box.material.density);
              placed = true;
            }
        }
      if (!placed)
        throw RunError("random filling of the shear box failed: the gas is too dense (box " +
                       std::to_string(box.length) + " x " + std::to_string(box.width) + " x " +
                       std::to_string(height) + " m); give it more height");
    }
  // Inserted in order of size at random places; numbered in space order for the pair loop.
  box.grains.sort_spatially(Vec3(box.length, box.width, height).asDiagonal());
}
namespace
{
void check_spec(const ShearTestSpec &s)
{
  auto positive = [](const char *name, double v, const char *unit) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw InputError(std::string(name) + " = " + std::to_string(v) + " " + unit + " is not allowed: it must be > 0");
  };
  positive("box length", s.length, "m");
  positive("box width", s.width, "m");
  positive("normal stress", s.normal_stress, "Pa");
  positive("shear velocity", s.shear_velocity, "m/s");
  positive("travel", s.travel, "m");
  positive("shear zone half thickness", s.zone_half_thickness, "m");
  if (!(s.nominal_solid_fraction > 0.3 && s.nominal_solid_fraction < 0.74))
    throw InputError("nominal solid fraction = " + std::to_string(s.nominal_solid_fraction) +
                     " is not allowed: it must lie in (0.3, 0.74)");
  if (!(s.residual_from >= 0.0 && s.residual_from < 1.0))
    throw InputError("residual window start = " + std::to_string(s.residual_from) + " is not allowed: it must lie in [0, 1)");
  if (s.n_grains < 10 && s.sample_in.empty())
    throw InputError("number of grains = " + std::to_string(s.n_grains) + " is not allowed: at least 10");
}

double mean(const std::vector<double> &v)
{
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}

/// Relaxes until the unbalanced force ratio is below tol (checked every 200 steps).
std::int64_t relax(ShearBox &box, double tol, std::int64_t max_steps, double damping)
{
  box.local_damping = damping;
  std::int64_t n = 0;
  while (n < max_steps)
    {
      box.run(200);
      n += 200;
      if (box.unbalanced_force_ratio() < tol && std::abs(box.plate_vz) < 1e-4)
        break;
    }
  box.local_damping = 0.0;
  return n;
}
} // namespace

std::vector<std::string> shear_history_columns()
{
  return {"time [s]", "displacement [m]", "shear stress [Pa]", "shear stress lower [Pa]",
          "normal stress [Pa]", "normal stress on plane [Pa]", "plate rise [m]", "liquid bonds per grain [-]",
          "coordination [-]", "unbalanced force ratio [-]", "water in bridges [m^3]"};
}

void prepare_sample(ShearBox &box, const ShearTestSpec &spec)
{
  Random rng(spec.seed);
  const auto d = sample_diameters(spec.sizes, spec.n_grains, rng);
  double vs = 0.0;
  for (double di : d)
    vs += law::pi / 6.0 * di * di * di;
  const double h_nominal = vs / (spec.nominal_solid_fraction * spec.length * spec.width);
  const double h_gas     = vs / (spec.gas_solid_fraction * spec.length * spec.width);
  box.length = spec.length;
  box.width  = spec.width;
  box.displacement = 0.0;
  box.shear_velocity = 0.0;
  fill_box_randomly(box, d, h_gas, spec.seed + 1);
  const double d_max = *std::max_element(d.begin(), d.end());
  box.split   = 0.5 * h_nominal; // only a line of the flat frames while u = 0
  box.plate_z = h_gas + 0.5 * d_max;
  box.plate_vz = 0.0;
  box.plate_load = spec.preparation_stress * box.area();
  const double m_sample = spec.material.density * vs;
  box.plate_mass = std::max(box.plate_load, 0.1 * m_sample * 9.81) / 9.81;
  box.material.friction = spec.preparation_friction;
  box.wall_friction = spec.preparation_friction;
  box.material.capillary = false;
  box.set_time_step_factor(spec.time_step_factor);
  box.initialize();
  // Free fall over the gas height takes sqrt(2 h / g); check equilibrium after that.
  std::int64_t n = 0;
  const auto fall = static_cast<std::int64_t>(std::sqrt(2.0 * h_gas / 9.81) / box.dt);
  box.local_damping = spec.preparation_damping;
  box.run(fall);
  n += fall;
  n += relax(box, 0.01, spec.max_preparation_steps - n, spec.preparation_damping);
  box.plate_vz = 0.0;
  for (std::size_t i = 0; i < box.grains.size(); ++i)
    box.grains.v[i].setZero(), box.grains.w[i].setZero();
  box.split = 0.5 * box.plate_z;
  box.material.friction = spec.material.friction;
  box.wall_friction = spec.wall_friction;
  box.initialize();
}

ShearTestResult run_shear_test(const ShearTestSpec &spec)
{
  check_spec(spec);
  const auto t0 = Clock::now();
  ShearTestResult r;
  ShearBox box;
  box.material      = spec.material;
  box.wall_friction = spec.wall_friction;
  box.wall_bridges  = spec.wall_bridges;
  box.skin_factor   = spec.skin_factor;
  box.flange        = spec.travel + 2.0 * spec.sizes.d_max;
  if (!spec.sample_in.empty())
    {
      box.load_sample(spec.sample_in);
      box.flange = spec.travel + 2.0 * 2.0 * *std::max_element(box.grains.r.begin(), box.grains.r.end());
      box.set_time_step_factor(spec.time_step_factor);
      box.initialize();
    }
  else
    {
      prepare_sample(box, spec);
      box.flange = spec.travel + 2.0 * spec.sizes.d_max;
      if (!spec.sample_out.empty())
        box.save_sample(spec.sample_out);
    }
  r.preparation_wall_s = seconds_since(t0);
  const std::int64_t steps0 = box.step_count;
  r.box_height_nominal = box.solid_volume() / (spec.nominal_solid_fraction * box.area());
  const double g = -box.gravity.z();
  double m_sample = 0.0;
  for (double m : box.grains.m)
    m_sample += m;

  // The dead weight on the plate that gives sigma_n on the shear plane.
  auto set_load = [&]() {
    const double w = spec.normal_stress * box.area() - box.weight_above_split();
    if (w < 0.0)
      throw InputError("normal stress = " + std::to_string(spec.normal_stress) +
                       " Pa is not allowed: the grains above the shear plane alone give " +
                       std::to_string(box.weight_above_split() / box.area()) + " Pa; give a larger normal stress");
    box.plate_load = w;
    box.plate_mass = std::max(w, 0.1 * m_sample * g) / g;
  };
  set_load();
  box.material.friction = spec.material.friction;
  relax(box, spec.relax_ufr, spec.max_relax_steps, 0.0);
  box.water.rule = spec.water_rule;
  box.wetting    = spec.wetting;
  box.set_water_content(spec.water_content);
  r.sample_at_wetting = sample_micro(box);
  if (spec.water_content > 0.0)
    relax(box, spec.relax_ufr, spec.max_relax_steps, 0.0);
  set_load();
  r.sample_height = box.plate_z;
  r.split         = box.split;
  r.box_solid_fraction = box.solid_fraction();
  r.plate_stress  = box.plate_load / box.area();
  r.time_step     = box.dt;

  // Shearing.
  io::CsvSeries csv;
  if (!spec.history_csv.empty())
    csv = io::CsvSeries(spec.history_csv, shear_history_columns());
  io::Progress progress("shear-box", spec.progress);
  box.shear_velocity = spec.shear_velocity;
  const double plate0 = box.plate_z;
  const auto n_shear = static_cast<std::int64_t>(std::ceil(spec.travel / (spec.shear_velocity * box.dt)));
  const std::int64_t every = std::max<std::int64_t>(1, spec.output_interval);
  std::vector<double> window_tau, window_tau_lower, window_sigma;
  std::vector<double> window_sigma_plane;
  double acc_tau = 0.0, acc_low = 0.0, acc_sig = 0.0, acc_plane = 0.0;
  std::int64_t acc_n = 0;
  for (std::int64_t s = 0; s < n_shear; ++s)
    {
      box.run(1);
      const double tau = box.shear_stress();
      if (!std::isfinite(tau))
        {
          r.nan_seen = true;
          throw RunError("shear stress became NaN at displacement " + std::to_string(box.displacement) +
                         " m: the run is unstable (reduce the time step factor)");
        }
      acc_tau += tau;
      acc_low += box.shear_stress_lower();
      acc_sig += box.plate_load / box.area();
      acc_plane += box.wall_forces()[ShearBox::plate_index].z() + box.wall_forces()[4].z() + box.wall_forces()[6].z();
      ++acc_n;
      if (acc_n == every || s + 1 == n_shear)
        {
          const double t_row = acc_tau / acc_n, l_row = acc_low / acc_n;
          // sigma_n: the plate's dead weight plus the grains above the plane (sampled once a row).
          const double above = box.weight_above_split() / box.area();
          const double sig = acc_sig / acc_n + above;
          const double plane = acc_plane / acc_n / box.area() + above;
          r.peak_shear_stress = std::max(r.peak_shear_stress, t_row);
          if (box.displacement >= spec.residual_from * spec.travel)
            {
              window_tau.push_back(t_row);
              window_tau_lower.push_back(l_row);
              window_sigma.push_back(sig);
              window_sigma_plane.push_back(plane);
            }
          if (!spec.history_csv.empty())
            {
              csv.add_row({box.time, box.displacement, t_row, l_row, sig, plane, box.plate_z - plate0,
                           2.0 * box.n_bridges() / box.grains.size(),
                           2.0 * box.n_contacts() / box.grains.size(), box.unbalanced_force_ratio(),
                           box.water_in_bridges()});
              if (csv.n_rows() % 200 == 0)
                csv.flush();
            }
          acc_tau = acc_low = acc_sig = acc_plane = 0.0;
          acc_n = 0;
          progress.update(double(s + 1) / n_shear);
        }
    }
  progress.finish();
  if (!spec.sheared_sample_out.empty())
    box.save_sample(spec.sheared_sample_out);
  if (!spec.history_csv.empty())
    csv.flush();
  r.residual_shear_stress = mean(window_tau);
  r.residual_shear_stress_lower = mean(window_tau_lower);
  r.normal_stress = mean(window_sigma);
  r.normal_stress_on_plane = mean(window_sigma_plane);
  double var = 0.0;
  for (double t : window_tau)
    var += (t - r.residual_shear_stress) * (t - r.residual_shear_stress);
  r.residual_shear_stress_std = window_tau.size() > 1 ? std::sqrt(var / (window_tau.size() - 1)) : 0.0;
  r.plate_rise = box.plate_z - plate0;
  r.sample_end = sample_micro(box);
  r.zone_end   = shear_zone_micro(box, spec.zone_half_thickness);
  const double dm = r.sample_end.d_mean;
  r.inertial_number = spec.shear_velocity / (2.0 * spec.zone_half_thickness) * dm *
                      std::sqrt(box.material.density / spec.normal_stress);
  r.stiffness_number = box.material.normal_stiffness / (spec.normal_stress * dm);
  r.shear_steps = n_shear;
  r.steps  = box.step_count - steps0;
  r.water  = box.water;
  r.wall_s = seconds_since(t0);
  return r;
}
} // namespace meniscus::dem
