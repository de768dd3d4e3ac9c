#include "dem/cell.h"
#include "dem/stepping.h"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

namespace meniscus::dem
{
namespace
{
std::array<int, 3> shift_components(std::uint8_t index)
{
  return {index / 9 - 1, (index / 3) % 3 - 1, index % 3 - 1};
}

// Key of a pair for history transfer across rebuilds: grain ids and an image shift whose
// components may lie in [-7, 7] after a re-wrap (4 bits each).
std::uint64_t pair_key(std::int64_t i, std::int64_t j, const std::array<long, 3> &n)
{
  std::uint64_t key = (static_cast<std::uint64_t>(i) << 40) | (static_cast<std::uint64_t>(j) << 12);
  for (int k = 0; k < 3; ++k)
    key |= static_cast<std::uint64_t>(n[k] + 8) << (4 * k);
  return key;
}
/// Pairs per batch of the force kernel: its columns (about 30 doubles per pair) stay in L1.
/// One batch of interacting pairs, stored by columns so that the laws vectorise over pairs.
struct alignas(64) PairBatch
{
  static constexpr std::size_t size = 32;
  // In: branch vector l = x_j + h n - x_i, radii, v_j - v_i, angular velocities, damping, and
  // the Cundall-Strack spring (updated in place).
  double b[3][size], ri[size], rj[size], dv[3][size], wi[3][size], wj[3][size], gn[size], u[3][size];
  // Out: contact force on j, torque increments of i and j, unit normal, gap, sliding (0 or 1).
  double f[3][size], ti[3][size], tj[3][size], n[3][size], gap[size], slide[size];
};

/// The step's constants of the contact laws (D and W row-major).
struct BatchLaws
{
  double D[9], W[9], k_n, mu, k_t, g_t, dt, inv_dt;
};

/// Sums over contacts: sum f (x) l (row-major), stiffness numerators, normal forces, counts.
struct BatchSums
{
  double fb[9] = {}, stiffness[6] = {}, normal_force = 0.0, contacts = 0.0, sliding = 0.0;
};

/// The contact laws on one batch: normal spring-dashpot and the tangential law, for the pairs in
/// contact (gap < 0); a pair held only by its bridge gets zero contact force here. No branch
/// depends on a pair, so the loop runs as SIMD over pairs; the sums are SIMD reductions (their
/// order is fixed by the batch layout, so runs stay reproducible bit for bit).
template <TangentialLaw tangential, bool stiffness>
void contact_batch(PairBatch &B, std::size_t nb, const BatchLaws &c, BatchSums &out)
{
  const double *D = c.D, *W = c.W;
  const double k_n = c.k_n, mu = c.mu, k_t = c.k_t, g_t = c.g_t, dt = c.dt, inv_dt = c.inv_dt;
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, s5 = 0, s6 = 0, s7 = 0, s8 = 0;
  double k0 = 0, k1 = 0, k2 = 0, k3 = 0, k4 = 0, k5 = 0, sum_fn = 0, n_touch = 0, n_slide = 0;
#pragma omp simd reduction(+ : s0, s1, s2, s3, s4, s5, s6, s7, s8, k0, k1, k2, k3, k4, k5, sum_fn, n_touch, n_slide)
  for (std::size_t k = 0; k < nb; ++k)
    {
      const double b0 = B.b[0][k], b1 = B.b[1][k], b2 = B.b[2][k];
      const double d2 = b0 * b0 + b1 * b1 + b2 * b2;
      const double d  = std::sqrt(d2);
      const double id = 1.0 / d;
      const law::Xyz n{b0 * id, b1 * id, b2 * id};
      const double gap   = d - (B.ri[k] + B.rj[k]);
      const bool   touch = gap < 0.0;
      // Lever arms meet at one point (l_i + l_j = |l|): rigid motions give zero v_rel.
      const double li = B.ri[k] + 0.5 * gap, lj = B.rj[k] + 0.5 * gap;
      double       v0 = B.dv[0][k] + (D[0] * b0 + D[1] * b1 + D[2] * b2);
      double       v1 = B.dv[1][k] + (D[3] * b0 + D[4] * b1 + D[5] * b2);
      double       v2 = B.dv[2][k] + (D[6] * b0 + D[7] * b1 + D[8] * b2);
      if constexpr (tangential != TangentialLaw::none)
        {
          // The spins' part of v_rel is tangential: a frictionless contact never sees it.
          const double a0 = li * B.wi[0][k] + lj * B.wj[0][k];
          const double a1 = li * B.wi[1][k] + lj * B.wj[1][k];
          const double a2 = li * B.wi[2][k] + lj * B.wj[2][k];
          v0 -= a1 * n.z - a2 * n.y;
          v1 -= a2 * n.x - a0 * n.z;
          v2 -= a0 * n.y - a1 * n.x;
        }
      const double vn = v0 * n.x + v1 * n.y + v2 * n.z;
      const double fn = touch ? law::normal_spring_dashpot(k_n, B.gn[k], gap, vn) : 0.0;
      const law::Xyz vs{v0 - vn * n.x, v1 - vn * n.y, v2 - vn * n.z};
      law::Xyz ft;
      double   slide; // 0 or 1: bools combined by '&&' or '&' stop GCC's vectoriser
      if constexpr (tangential == TangentialLaw::cundall_strack)
        {
          // The spring turns with the cell spin (W is zero without one: u is then unchanged).
          const double u0 = B.u[0][k], u1 = B.u[1][k], u2 = B.u[2][k];
          law::Xyz u{u0 + dt * (W[0] * u0 + W[1] * u1 + W[2] * u2), u1 + dt * (W[3] * u0 + W[4] * u1 + W[5] * u2),
                     u2 + dt * (W[6] * u0 + W[7] * u1 + W[8] * u2)};
          slide = law::cundall_strack(k_t, mu, fn, n, vs, dt, u, ft) ? 1.0 : 0.0;
          B.u[0][k] = u.x, B.u[1][k] = u.y, B.u[2][k] = u.z;
        }
      else if constexpr (tangential == TangentialLaw::viscous_coulomb)
        {
          ft    = law::viscous_coulomb(g_t, mu, fn, vs);
          const double ft2 = ft.x * ft.x + ft.y * ft.y + ft.z * ft.z, cap2 = (mu * fn) * (mu * fn) * (1.0 - 1e-12);
          slide = (fn > 0.0 ? 1.0 : 0.0) * (ft2 >= cap2 ? 1.0 : 0.0);
        }
      else
        {
          // Every contact sits on a Coulomb cone of zero opening: sliding, with no force.
          ft    = {0.0, 0.0, 0.0};
          slide = 1.0;
        }
      slide = touch ? slide : 0.0;
      ft = {touch ? ft.x : 0.0, touch ? ft.y : 0.0, touch ? ft.z : 0.0};
      const double F0 = fn * n.x + ft.x, F1 = fn * n.y + ft.y, F2 = fn * n.z + ft.z;
      B.f[0][k] = F0, B.f[1][k] = F1, B.f[2][k] = F2;
      // Only the capillary forces read the normals back, but leaving these stores out of the
      // dry kernel (a template switch) made GCC 12 compile the loop otherwise: 1.5x the time
      // per step and results changed in the last bit (in-process A/B, 2026-12-21).
      B.n[0][k] = n.x, B.n[1][k] = n.y, B.n[2][k] = n.z;
      if constexpr (tangential != TangentialLaw::none)
        {
          const double x0 = n.y * ft.z - n.z * ft.y, x1 = n.z * ft.x - n.x * ft.z, x2 = n.x * ft.y - n.y * ft.x;
          B.ti[0][k] = -li * x0, B.ti[1][k] = -li * x1, B.ti[2][k] = -li * x2;
          B.tj[0][k] = -lj * x0, B.tj[1][k] = -lj * x1, B.tj[2][k] = -lj * x2;
        }
      B.gap[k]   = gap;
      B.slide[k] = slide;
      s0 += F0 * b0, s1 += F0 * b1, s2 += F0 * b2;
      s3 += F1 * b0, s4 += F1 * b1, s5 += F1 * b2;
      s6 += F2 * b0, s7 += F2 * b1, s8 += F2 * b2;
      if constexpr (stiffness)
        {
          // Instantaneous response to a one-step strain increment: spring and dashpot.
          const double kd = touch ? (k_n + B.gn[k] * inv_dt) * d2 : 0.0;
          const double q0 = n.x * n.x, q1 = n.y * n.y, q2 = n.z * n.z;
          k0 += kd * q0 * q0, k1 += kd * q1 * q1, k2 += kd * q2 * q2;
          k3 += kd * q1 * q2, k4 += kd * q0 * q2, k5 += kd * q0 * q1;
        }
      sum_fn += fn;
      n_touch += touch ? 1.0 : 0.0;
      n_slide += slide;
    }
  const double s[9] = {s0, s1, s2, s3, s4, s5, s6, s7, s8}, kk[6] = {k0, k1, k2, k3, k4, k5};
  for (int e = 0; e < 9; ++e)
    out.fb[e] += s[e];
  for (int e = 0; e < 6; ++e)
    out.stiffness[e] += kk[e];
  out.normal_force += sum_fn;
  out.contacts += n_touch;
  out.sliding += n_slide;
}
} // namespace

void Grains::add(const Vec3 &pos, double radius, double density)
{
  const double mass = density * 4.0 / 3.0 * law::pi * radius * radius * radius;
  x.push_back(pos);
  v.push_back(Vec3::Zero());
  w.push_back(Vec3::Zero());
  f.push_back(Vec3::Zero());
  t.push_back(Vec3::Zero());
  r.push_back(radius);
  m.push_back(mass);
  inv_m.push_back(1.0 / mass);
  inv_inertia.push_back(1.0 / (0.4 * mass * radius * radius));
}

double Grains::kinetic_energy() const
{
  double e = 0.0;
  for (std::size_t i = 0; i < size(); ++i)
    e += 0.5 * m[i] * v[i].squaredNorm() + 0.5 / inv_inertia[i] * w[i].squaredNorm();
  return e;
}

double Grains::mean_net_force() const
{
  double s = 0.0;
  for (const auto &fi : f)
    s += fi.norm();
  return size() ? s / size() : 0.0;
}

void Grains::sort_spatially(const Mat3 &h)
{
  const std::size_t n = size();
  if (n < 2)
    return;
  // About one grain per Morton bin; 10 bits per axis is far beyond any cell we run.
  int bits = 1;
  while (bits < 10 && (std::size_t(1) << (3 * bits)) < n)
    ++bits;
  const Mat3 hinv = h.inverse();
  std::vector<std::pair<std::uint64_t, std::size_t>> key(n);
  for (std::size_t i = 0; i < n; ++i)
    {
      const Vec3 s = hinv * x[i];
      std::uint64_t code = 0;
      for (int k = 0; k < 3; ++k)
        {
          const double frac = s[k] - std::floor(s[k]);
          const auto   c    = static_cast<std::uint64_t>(std::min(frac * (1 << bits), (1 << bits) - 1.0));
          for (int b = 0; b < bits; ++b)
            code |= ((c >> b) & 1u) << (3 * b + k);
        }
      key[i] = {code, i};
    }
  std::sort(key.begin(), key.end());
  auto permute = [&](auto &a) {
    auto old = a;
    for (std::size_t i = 0; i < n; ++i)
      a[i] = old[key[i].second];
  };
  permute(x), permute(v), permute(w), permute(f), permute(t);
  permute(r), permute(m), permute(inv_m), permute(inv_inertia);
}

void Grains::clear_motion()
{
  std::fill(v.begin(), v.end(), Vec3::Zero());
  std::fill(w.begin(), w.end(), Vec3::Zero());
}

void check_near_margin_fraction(double fraction)
{
  if (!(fraction >= 0.0) || !std::isfinite(fraction))
    throw InputError("near margin fraction = " + std::to_string(fraction) +
                     " is not allowed: a finite number >= 0 (fraction of the Verlet skin)");
}

double PeriodicCell::critical_time_step() const
{
  return std::sqrt(grains.min_mass() / material.normal_stiffness);
}

void check_viscous_time_step(const Material &m, double dt, double m_min, double factor, bool forcible)
{
  if (m.tangential_law != TangentialLaw::viscous_coulomb)
    return;
  const double limit = law::viscous_friction_time_step_limit(m.tangential_viscosity, m_min);
  if (dt <= limit)
    return;
  std::ostringstream msg;
  msg << "time step factor = " << factor << " gives dt = " << dt << " s, above the stable limit of the viscous "
      << "friction (seed paper eq. 2) m_min / (14 gamma_t) = " << limit << " s at tangential viscosity = "
      << m.tangential_viscosity << " N s/m and a lightest grain of " << m_min << " kg (beyond it the contacts "
      << "chatter at the Coulomb cap); allowed: time step factor <= " << factor * limit / dt
      << ", or tangential viscosity <= " << m.tangential_viscosity * limit / dt
      << " N s/m at this factor" << (forcible ? ", or set 'force time step'" : "");
  throw InputError(msg.str());
}

void PeriodicCell::set_time_step_factor(double factor, bool force)
{
  // 0.5: leapfrog on a grain held by several springs, with the rotational inertia 2/5 m r^2
  // coupling the tangential springs, loses stability near 0.6-0.7 sqrt(m_min/k_n).
  constexpr double max_factor = 0.5;
  if (!(factor > 0.0) || !std::isfinite(factor))
    throw InputError("time step factor = " + std::to_string(factor) + " is not allowed: it must be a positive number");
  if (factor > max_factor && !force)
    throw InputError("time step factor = " + std::to_string(factor) +
                     " exceeds the stable limit " + std::to_string(max_factor) +
                     " (dt = factor * sqrt(m_min/k_n)); set 'force time step' to run anyway");
  const double new_dt = factor * critical_time_step();
  if (!force) // checked before dt changes: a refused factor leaves the cell as it was
    check_viscous_time_step(material, new_dt, grains.min_mass(), factor, true);
  dt = new_dt;
}

double PeriodicCell::solid_volume() const
{
  double v = 0.0;
  for (double r : grains.r)
    v += 4.0 / 3.0 * law::pi * r * r * r;
  return v;
}

Vec3 PeriodicCell::shift_vector(const Pair &p) const
{
  const auto n = shift_components(p.shift);
  return h.col(0) * n[0] + h.col(1) * n[1] + h.col(2) * n[2];
}

void PeriodicCell::refresh_pair_damping()
{
  for (auto &p : pairs_)
    p.gamma_n = law::normal_damping(material.damping_ratio, grains.m[p.i], grains.m[p.j], material.normal_stiffness);
}

void PeriodicCell::initialize()
{
  if (grains.size() < 2)
    throw InputError("a periodic cell needs at least 2 grains, got " + std::to_string(grains.size()));
  r_max_ = *std::max_element(grains.r.begin(), grains.r.end());
  const double d_mean = 2.0 * std::accumulate(grains.r.begin(), grains.r.end(), 0.0) / grains.size();
  skin_ = skin_factor * d_mean;
  if (dt <= 0.0)
    set_time_step_factor(0.1);
  update_range();
  refresh_pair_damping();
  rebuild_neighbours();
}

void PeriodicCell::update_range()
{
  range_ = 0.0;
  if (!material.capillary)
    return;
  if (water.share > 0.0)
    range_ = (1.0 + 0.5 * material.contact_angle) * std::cbrt(water.share * 2.0 * r_max_);
  for (std::size_t p = 0; p < bridges_.size(); ++p)
    if (pairs_[p].state & Pair::has_bridge)
      range_ = std::max(range_, bridges_[p].law.rupture_distance);
}

void PeriodicCell::run(std::int64_t n)
{
  for (std::int64_t s = 0; s < n; ++s)
    timed_step(
      times, material, [this] { return needs_rebuild(); }, [this] { rebuild_neighbours(); },
      [this](auto law, auto wet) {
        // Without friction both tangential laws give no force: the kernel leaves out the spins,
        // the springs and the torques (the grains' spins then never change).
        if (material.friction == 0.0)
          compute_forces<TangentialLaw::none, decltype(wet)::value>();
        else
          compute_forces<decltype(law)::value, decltype(wet)::value>();
      },
      [this] { integrate(); });
}

template <TangentialLaw tangential, bool wet>
void PeriodicCell::compute_forces()
{
  Grains &g = grains;
  std::fill(g.f.begin(), g.f.end(), Vec3::Zero());
  std::fill(g.t.begin(), g.t.end(), Vec3::Zero());
  refresh_shift_table();

  // The spin of the cell is carried by the lattice; grains' angular velocities are fluctuations
  // about it. The relative velocity at a contact therefore sees only the stretching D of the
  // affine field, and a rigid rotation of the cell produces no sliding.
  BatchLaws laws;
  const Mat3 D = 0.5 * (L + L.transpose());
  const Mat3 W = 0.5 * (L - L.transpose());
  for (int c = 0; c < 3; ++c)
    for (int e = 0; e < 3; ++e)
      {
        laws.D[3 * c + e] = D(c, e);
        laws.W[3 * c + e] = W(c, e);
      }
  laws.k_n    = material.normal_stiffness;
  laws.mu     = material.friction;
  laws.k_t    = material.tangential_stiffness;
  laws.g_t    = material.tangential_viscosity;
  laws.dt     = dt;
  laws.inv_dt = 1.0 / dt;
  const double *x = g.x.data()->data(), *r = g.r.data();
  const double *v = g.v.data()->data(), *w = g.w.data()->data();
  double *f = g.f.data()->data(), *t = g.t.data()->data();

  BatchSums sums;
  double s_cap[9] = {};
  std::int64_t n_bridges = 0;
  PairBatch B;

  // Both passes run on one chunk of the list before the next: pass 2 then finds the chunk's
  // pair records still in L1 (the list of an 8000-grain wet cell is several MB). Chunks of 256
  // and 4096 list pairs took 1.029x and 1.023x the time per step at 8000 grains, dry (in-process
  // A/B, 2026-12-21, Zen 5).
  constexpr std::size_t chunk = 1024;
  active_.resize(chunk);
  // Branch vectors and radii of the chunk's interacting pairs, as pass 1 computed them: pass 2
  // takes them from here instead of gathering the grains' positions again.
  chunk_columns_.resize(5 * chunk);
  double *cb0 = chunk_columns_.data(), *cb1 = cb0 + chunk, *cb2 = cb1 + chunk, *cri = cb2 + chunk,
         *crj = cri + chunk;
  std::int64_t n_interacting = 0;
  if (!near_valid_ || near_list_expired())
    build_near_list<wet>();
  // Chunks are cut at the same list indices whatever the near list holds, so that the
  // batches, hence the order of every sum, do not depend on near_margin_fraction.
  std::size_t c1 = 0;
  for (std::size_t l0 = 0; l0 < pairs_.size(); l0 += chunk)
    {
      const std::size_t c0 = c1;
      c1 = static_cast<std::size_t>(
        std::lower_bound(near_.begin() + c0, near_.end(), static_cast<std::uint32_t>(l0 + chunk)) - near_.begin());
      // Pass 1: which list pairs interact this step. About half of a Verlet list is not in
      // contact, and that half is unpredictable: branching on it costs a mispredicted branch
      // per pair. The pairs that interact are compacted without branches; a pair that does not
      // interact loses its state here (its spring restarts from zero at the next contact).
      // Measured and not kept (in-process A/B, 2026-12-21, bitwise the same results): near
      // records carrying i, j and the shift, with the test setting bits of 64-bit words that
      // are then read off with ctz. Alone, that loop took 4.4-4.9 ns per near pair against
      // 7.0-8.0 for this one, but the step as a whole took 0.98x (dry), 1.02x (wet) and 1.03x
      // (8000 grains) the time: the gathers of pass 2 then wait on one more index.
      std::size_t n_active = 0;
      for (std::size_t q = c0; q < c1; ++q)
        {
          const std::uint32_t p = near_[q];
          Pair &P = pairs_[p];
          const double *xi = x + 3 * P.i, *xj = x + 3 * P.j, *s = shift_table_[P.shift].data();
          const double b0 = xj[0] + s[0] - xi[0], b1 = xj[1] + s[1] - xi[1], b2 = xj[2] + s[2] - xi[2];
          const double ri = r[P.i], rj = r[P.j], rsum = ri + rj;
          bool touch = b0 * b0 + b1 * b1 + b2 * b2 < rsum * rsum;
          if constexpr (wet)
            touch |= (P.state & Pair::has_bridge) != 0;
          P.state &= static_cast<std::uint8_t>(-static_cast<int>(touch));
          active_[n_active] = p;
          cb0[n_active] = b0, cb1[n_active] = b1, cb2[n_active] = b2, cri[n_active] = ri, crj[n_active] = rj;
          n_active += touch;
        }
      n_interacting += static_cast<std::int64_t>(n_active);

      // Pass 2, in batches of interacting pairs: gather their grains into the batch's columns,
      // run the laws on the columns in a loop without branches (vectorised: the laws are
      // selects), and scatter forces, torques and history back in list order. The columns cost
      // memory traffic, and the laws' vectorisation pays for it: one scalar loop that gathers,
      // runs the laws and scatters pair by pair took 1.20x (dry), 1.31x (wet) and 1.33x (dry,
      // 8000 grains) the time of this kernel (in-process A/B, 2026-12-21).
      for (std::size_t a0 = 0; a0 < n_active; a0 += PairBatch::size)
        {
          const std::size_t nb = std::min(PairBatch::size, n_active - a0);
          for (std::size_t k = 0; k < nb; ++k)
            {
              const Pair   &P  = pairs_[active_[a0 + k]];
              const double *vi = v + 3 * P.i, *vj = v + 3 * P.j, *wi = w + 3 * P.i, *wj = w + 3 * P.j;
              // A new contact starts its spring from zero.
              const bool was_touching = P.state & Pair::in_contact;
              for (int c = 0; c < 3; ++c)
                {
                  B.dv[c][k] = vj[c] - vi[c];
                  if constexpr (tangential != TangentialLaw::none)
                    {
                      B.wi[c][k] = wi[c];
                      B.wj[c][k] = wj[c];
                    }
                  if constexpr (tangential == TangentialLaw::cundall_strack)
                    B.u[c][k] = was_touching ? P.u_t[c] : 0.0;
                }
              B.gn[k] = P.gamma_n;
            }
          for (std::size_t k = 0; k < nb; ++k)
            {
              B.b[0][k] = cb0[a0 + k], B.b[1][k] = cb1[a0 + k], B.b[2][k] = cb2[a0 + k];
              B.ri[k] = cri[a0 + k], B.rj[k] = crj[a0 + k];
            }

          if (compute_stiffness)
            contact_batch<tangential, true>(B, nb, laws, sums);
          else
            contact_batch<tangential, false>(B, nb, laws, sums);

          // The list is sorted by i with j > i, so within a row only the i-side updates touch
          // grain i: its force and torque stay in registers while the row lasts instead of being
          // read back, pair after pair, from the store the pair before has just made. The sums
          // are the same, in the same order (bitwise the same results). Measured (in-process
          // A/B): 3.8 % less time per step on a dense 400-grain cell at 100 kPa, 4 % at 1000
          // grains, 1-2 % more at 8000.
          std::int32_t row = -1;
          double       fr[3] = {}, tr[3] = {};
          for (std::size_t k = 0; k < nb; ++k)
            {
              const std::size_t p = active_[a0 + k];
              Pair &P = pairs_[p];
              if (P.i != row)
                {
                  if (row >= 0)
                    for (int c = 0; c < 3; ++c)
                      f[3 * row + c] = fr[c], t[3 * row + c] = tr[c];
                  row = P.i;
                  for (int c = 0; c < 3; ++c)
                    fr[c] = f[3 * row + c], tr[c] = t[3 * row + c];
                }
              const double gap = B.gap[k];
              if (gap < 0.0)
                {
                  P.state = static_cast<std::uint8_t>((P.state & Pair::has_bridge) | Pair::in_contact |
                                                      (B.slide[k] != 0.0 ? Pair::sliding : 0));
                  if constexpr (tangential == TangentialLaw::cundall_strack)
                    P.u_t = Vec3(B.u[0][k], B.u[1][k], B.u[2][k]);
                  else if constexpr (tangential == TangentialLaw::none)
                    P.u_t = Vec3::Zero(); // a spring on a zero cap, as the spring law leaves it
                }
              else
                P.state &= Pair::has_bridge;
              double F[3] = {B.f[0][k], B.f[1][k], B.f[2][k]}; // on j

              if constexpr (wet)
                {
                  Bridge &Br = bridges_[p];
                  if (update_bridge(water, material, P.state, Br, gap, B.ri[k] + B.rj[k], B.ri[k], B.rj[k]))
                    {
                      const double fc = law::capillary_force(Br.law, gap);
                      for (int c = 0; c < 3; ++c)
                        {
                          const double fcc = fc * B.n[c][k];
                          for (int e = 0; e < 3; ++e)
                            s_cap[3 * c + e] -= fcc * B.b[e][k];
                          F[c] += fcc;
                        }
                      ++n_bridges;
                    }
                }
              double *fj = f + 3 * P.j, *tj = t + 3 * P.j;
              for (int c = 0; c < 3; ++c)
                {
                  fj[c] += F[c];
                  fr[c] -= F[c];
                  if constexpr (tangential != TangentialLaw::none)
                    {
                      tr[c] += B.ti[c][k];
                      tj[c] += B.tj[c][k];
                    }
                }
            }
          if (row >= 0)
            for (int c = 0; c < 3; ++c)
              f[3 * row + c] = fr[c], t[3 * row + c] = tr[c];
        }
    }

  const double inv_v = 1.0 / volume();
  for (int c = 0; c < 3; ++c)
    for (int e = 0; e < 3; ++e)
      {
        stress_contact_(c, e)   = -sums.fb[3 * c + e] * inv_v;
        stress_capillary_(c, e) = s_cap[3 * c + e] * inv_v;
      }
  for (int k = 0; k < 6; ++k)
    stiffness_[k] = sums.stiffness[k] * inv_v;
  sum_contact_force_ = sums.normal_force;
  n_contacts_ = static_cast<std::int64_t>(sums.contacts);
  n_bridges_  = n_bridges;
  n_sliding_  = static_cast<std::int64_t>(sums.sliding);
  n_interacting_ = n_interacting;
}

template <bool damped, bool kinetic>
void PeriodicCell::integrate_grains(const Mat3 &A)
{
  // Plain loops over the coordinate arrays: with 3-vectors the compiler otherwise mixes packed
  // and scalar stores to the same element and stalls on store forwarding.
  Grains &g = grains;
  const std::size_t n = g.size();
  double *x = g.x.data()->data(), *v = g.v.data()->data(), *w = g.w.data()->data();
  double *moved = x_at_build_.data()->data();
  const double *f = g.f.data()->data(), *t = g.t.data()->data();
  const double *inv_m = g.inv_m.data(), *inv_i = g.inv_inertia.data();
  const double step = dt, alpha = local_damping;
  // Cundall's local non-viscous damping: removes a fraction alpha of the force's power whatever
  // the velocity magnitude; only for relaxation phases (it is not physical).
  auto damp = [alpha](double force, double vel) {
    return vel != 0.0 ? force - std::copysign(alpha * std::abs(force), vel) : force;
  };
  double max_d2 = max_disp2_;
  double kin[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < n; ++i)
    {
      double *xi = x + 3 * i, *vi = v + 3 * i, *wi = w + 3 * i, *mi = moved + 3 * i;
      const double cm = step * inv_m[i], ci = step * inv_i[i];
      double vn[3], dx[3];
      for (int k = 0; k < 3; ++k)
        {
          const double fk = damped ? damp(f[3 * i + k], vi[k]) : f[3 * i + k];
          const double tk = damped ? damp(t[3 * i + k], wi[k]) : t[3 * i + k];
          vn[k] = vi[k] + cm * fk;
          wi[k] += ci * tk;
          dx[k] = step * vn[k];
        }
      const double x0 = xi[0], x1 = xi[1], x2 = xi[2];
      for (int k = 0; k < 3; ++k)
        {
          vi[k] = vn[k];
          xi[k] = A(k, 0) * x0 + A(k, 1) * x1 + A(k, 2) * x2 + dx[k];
          mi[k] += dx[k]; // fluctuating displacement since the last build
        }
      max_d2 = std::max(max_d2, mi[0] * mi[0] + mi[1] * mi[1] + mi[2] * mi[2]);
      if constexpr (kinetic)
        {
          const double m = 1.0 / inv_m[i];
          kin[0] += m * vn[0] * vn[0];
          kin[1] += m * vn[1] * vn[1];
          kin[2] += m * vn[2] * vn[2];
          kin[3] += m * vn[1] * vn[2];
          kin[4] += m * vn[0] * vn[2];
          kin[5] += m * vn[0] * vn[1];
        }
    }
  max_disp2_ = max_d2;
  // A sum of per-step maxima: no grain has moved farther since the near list was drawn. In a
  // loop of its own: computed in the loop above, it changed the round-off of the compiled
  // position update, hence every trajectory (found against the previous build).
  double max_v2 = 0.0;
  for (std::size_t i = 0; i < 3 * n; i += 3)
    max_v2 = std::max(max_v2, v[i] * v[i] + v[i + 1] * v[i + 1] + v[i + 2] * v[i + 2]);
  near_disp_ += step * std::sqrt(max_v2);
  // -sum m v (x) v, divided by the volume of the new cell in integrate().
  stress_kinetic_ << kin[0], kin[5], kin[4], kin[5], kin[1], kin[3], kin[4], kin[3], kin[2];
  stress_kinetic_ *= -1.0;
}

void PeriodicCell::integrate()
{
  // Second-order map of dh/dt = L h: with a spin, I + L dt alone would grow the volume by
  // (omega dt)^2 per step, i.e. create stress out of a rigid rotation.
  const Mat3 Ldt = dt * L;
  const Mat3 A   = Mat3::Identity() + Ldt + 0.5 * Ldt * Ldt;
  const bool damped = local_damping > 0.0;
  if (damped)
    kinetic_stress ? integrate_grains<true, true>(A) : integrate_grains<true, false>(A);
  else
    kinetic_stress ? integrate_grains<false, true>(A) : integrate_grains<false, false>(A);
  h = A * h;
  stress_kinetic_ /= volume();
  strain += dt * 0.5 * (L + L.transpose());
  time += dt;
  ++step_count;
}

bool PeriodicCell::needs_rebuild() const
{
  // A pair outside the list was farther than R_i + R_j + range + skin at the last build. Its
  // distance has since shrunk by at most twice the largest fluctuating displacement plus the
  // affine change |F_rel - I| * (cut-off): rebuild before that can eat the skin.
  const Mat3   Frel = h * h_at_build_.inverse() - Mat3::Identity();
  const double cut  = 2.0 * r_max_ + range_ + skin_;
  return 2.0 * std::sqrt(max_disp2_) + Frel.norm() * cut > 0.9 * skin_;
}

bool PeriodicCell::near_list_expired() const
{
  // A pair left out was at least near_margin_ beyond contact and at most near_reach_ apart. Its
  // gap has since shrunk by at most twice the largest fluctuating motion plus the affine
  // change |F_rel - I| * near_reach_ (as in needs_rebuild, one level down).
  if (near_margin_ != near_margin_fraction * skin_) // the setting changed: take it up now
    return true;
  const Mat3 Frel = h * h_at_near_.inverse() - Mat3::Identity();
  return 2.0 * near_disp_ + Frel.norm() * near_reach_ > 0.9 * near_margin_;
}

void PeriodicCell::refresh_shift_table()
{
  for (std::uint8_t k = 0; k < 27; ++k)
    {
      const auto c = shift_components(k);
      shift_table_[k] = h.col(0) * c[0] + h.col(1) * c[1] + h.col(2) * c[2];
    }
}

template <bool wet>
void PeriodicCell::build_near_list()
{
  // shift_table_ is current: compute_forces, the only caller, has just refreshed it.
  const double *x = grains.x.data()->data(), *r = grains.r.data();
  check_near_margin_fraction(near_margin_fraction);
  near_margin_ = near_margin_fraction * skin_;
  near_reach_  = 0.0;
  near_.clear();
  for (std::size_t p = 0; p < pairs_.size(); ++p)
    {
      Pair &P = pairs_[p];
      const double *xi = x + 3 * P.i, *xj = x + 3 * P.j, *s = shift_table_[P.shift].data();
      const double b0 = xj[0] + s[0] - xi[0], b1 = xj[1] + s[1] - xi[1], b2 = xj[2] + s[2] - xi[2];
      const double d2 = b0 * b0 + b1 * b1 + b2 * b2, reach = r[P.i] + r[P.j] + near_margin_;
      bool keep = d2 < reach * reach;
      if constexpr (wet)
        keep |= (P.state & Pair::has_bridge) != 0;
      if (keep)
        near_.push_back(static_cast<std::uint32_t>(p));
      else
        {
          P.state    = 0; // apart and unbridged: what the step's contact test would leave
          near_reach_ = std::max(near_reach_, d2);
        }
    }
  near_reach_ = std::sqrt(near_reach_);
  near_disp_  = 0.0;
  h_at_near_  = h;
  near_valid_ = true;
  ++n_near_builds_;
}

void PeriodicCell::rebuild_neighbours()
{
  if (material.capillary && water.rule == WaterRule::redistribute && bridges_.size() == pairs_.size())
    {
      redistribute_water(water, material, [this](auto &&f) {
        for (std::size_t p = 0; p < pairs_.size(); ++p)
          if (pairs_[p].state & Pair::has_bridge)
            {
              const Pair &P = pairs_[p];
              f(grains.r[P.i] + grains.r[P.j], grains.r[P.i], grains.r[P.j], bridges_[p]);
            }
      });
      update_range();
    }
  // 1. Lattice reduction: the same periodic lattice in a basis with the least skew, so that the
  //    cell stays searchable at any shear strain (a Lees-Edwards-like flip in 3D).
  Eigen::Matrix3i M = Eigen::Matrix3i::Identity();
  for (int sweep = 0; sweep < 16; ++sweep)
    {
      bool changed = false;
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c)
          {
            if (a == c)
              continue;
            const double k = std::round(h.col(a).dot(h.col(c)) / h.col(c).squaredNorm());
            // A loaded run reduces at every rebuild, so k stays of the order of the shear strain
            // since the last one; beyond 1e6 the lattice is not a packing's (and would overflow M).
            if (!(std::abs(k) <= 1e6))
              throw RunError("periodic cell too skewed to reduce: lattice vector " + std::to_string(a) +
                             " projects " + std::to_string(k) + " times lattice vector " + std::to_string(c) +
                             " (at most 1e6)");
            if (k != 0.0)
              {
                h.col(a) -= k * h.col(c);
                M.col(a) -= static_cast<int>(k) * M.col(c);
                changed = true;
              }
          }
      if (!changed)
        break;
    }
  const Eigen::Matrix3i Minv = M.cast<double>().inverse().array().round().cast<int>().matrix();

  // 2. Wrap positions into the reduced cell, remembering the integer offsets.
  const Mat3 hinv = h.inverse();
  std::vector<std::array<long, 3>> wrap(grains.size());
  for (std::size_t i = 0; i < grains.size(); ++i)
    {
      const Vec3 s = hinv * grains.x[i];
      for (int k = 0; k < 3; ++k)
        wrap[i][k] = static_cast<long>(std::floor(s[k]));
      grains.x[i] -= h.col(0) * wrap[i][0] + h.col(1) * wrap[i][1] + h.col(2) * wrap[i][2];
    }

  // 3. History of the old list, keyed in the new basis: n' = M^-1 n + w_j - w_i.
  struct History
  {
    std::int64_t i, j;
    std::array<long, 3> n;
    std::size_t old; ///< index in the old list
    bool flipped;    ///< i and j swapped since: the spring points the other way
  };
  std::vector<History> history;
  history.reserve(pairs_.size());
  for (std::size_t p = 0; p < pairs_.size(); ++p)
    {
      const Pair &P = pairs_[p];
      if (!P.state)
        continue;
      const auto c = shift_components(P.shift);
      const Eigen::Vector3i nn = Minv * Eigen::Vector3i(c[0], c[1], c[2]);
      std::array<long, 3> n;
      bool representable = true;
      for (int k = 0; k < 3; ++k)
        {
          n[k] = nn[k] + wrap[P.j][k] - wrap[P.i][k];
          representable &= std::abs(n[k]) <= 7;
        }
      if (representable)
        history.push_back({P.i, P.j, n, p, false});
      else if (P.state & Pair::has_bridge && p < bridges_.size())
        {
          water.free += bridges_[p].volume; // a bridge this far apart has broken long since
          ++water.ruptured;
        }
    }

  // 4. A cell thinner than the interaction cut-off along a lattice vector is doubled along it,
  //    as long as max_grains allows (see replicate_if_thin()).
  replicate_if_thin([&history](std::size_t n_old, int axis) {
    const std::size_t count = history.size();
    for (std::size_t e = 0; e < count; ++e)
      for (long copy = 1; copy >= 0; --copy)
        {
          // Copy `copy` of i sits at x_i + copy a; its partner j + n a is the copy
          // (copy + n) mod 2 of j, in the image floor((copy + n) / 2) of the doubled vector.
          History h = history[e];
          const long m = copy + h.n[axis];
          const long q = ((m % 2) + 2) % 2;
          h.i += copy * static_cast<std::int64_t>(n_old);
          h.j += q * static_cast<std::int64_t>(n_old);
          h.n[axis] = (m - q) / 2;
          if (h.i > h.j)
            {
              std::swap(h.i, h.j);
              for (auto &c : h.n)
                c = -c;
              h.flipped = !h.flipped;
            }
          if (copy == 1)
            history.push_back(h);
          else
            history[e] = h;
        }
  });

  std::vector<std::pair<std::uint64_t, std::size_t>> keys(history.size());
  for (std::size_t e = 0; e < history.size(); ++e)
    keys[e] = {pair_key(history[e].i, history[e].j, history[e].n), e};
  std::sort(keys.begin(), keys.end());
  std::vector<Pair>   old_pairs   = std::move(pairs_);
  std::vector<Bridge> old_bridges = std::move(bridges_);
  pairs_.clear();
  bridges_.clear();

  build_list();

  if (material.capillary)
    bridges_.assign(pairs_.size(), Bridge{});
  std::vector<char> transferred(history.size(), 0);
  for (std::size_t p = 0; p < pairs_.size(); ++p)
    {
      Pair &P = pairs_[p];
      const auto c = shift_components(P.shift);
      const auto key = pair_key(P.i, P.j, {c[0], c[1], c[2]});
      auto it = std::lower_bound(keys.begin(), keys.end(), std::make_pair(key, std::size_t(0)));
      if (it != keys.end() && it->first == key)
        {
          const History &H = history[it->second];
          const Pair    &O = old_pairs[H.old];
          P.state = O.state;
          P.u_t   = H.flipped ? Vec3(-O.u_t) : O.u_t;
          if (material.capillary && H.old < old_bridges.size())
            bridges_[p] = old_bridges[H.old];
          transferred[it->second] = 1;
        }
    }
  // A bridge that found no pair is beyond the search range, hence beyond its rupture distance:
  // its water goes back to the free water rather than vanishing.
  for (std::size_t e = 0; e < history.size(); ++e)
    if (!transferred[e] && (old_pairs[history[e].old].state & Pair::has_bridge) && history[e].old < old_bridges.size())
      {
        water.free += old_bridges[history[e].old].volume;
        ++water.ruptured;
      }
  ++n_rebuilds_;
}

double PeriodicCell::height(int k) const
{
  return volume() / h.col((k + 1) % 3).cross(h.col((k + 2) % 3)).norm();
}

template <class RemapPairs>
void PeriodicCell::replicate_if_thin(RemapPairs &&remap_pairs)
{
  const double cut = 2.0 * r_max_ + range_ + skin_;
  for (;;)
    {
      int thin = 0;
      for (int k = 1; k < 3; ++k)
        if (height(k) < height(thin))
          thin = k;
      const std::size_t n = grains.size();
      if (!(height(thin) < cut) || 2 * n > max_grains)
        return;
      // The doubled cell holds the same infinite periodic packing, so every force, the
      // stress and the tangent stay what they were; only the period along a doubles.
      const Vec3 a = h.col(thin);
      auto twice = [n](auto &v) {
        v.reserve(2 * n);
        for (std::size_t i = 0; i < n; ++i)
          v.push_back(v[i]);
      };
      Grains &g = grains;
      twice(g.x), twice(g.v), twice(g.w), twice(g.f), twice(g.t);
      twice(g.r), twice(g.m), twice(g.inv_m), twice(g.inv_inertia);
      for (std::size_t i = n; i < 2 * n; ++i)
        g.x[i] += a;
      h.col(thin) = 2.0 * a;
      remap_pairs(n, thin);
      // Water is extensive: the doubled cell holds twice of it, at the same content and share.
      water.total *= 2.0;
      water.free *= 2.0;
    }
}

void PeriodicCell::build_list()
{
  const std::size_t n = grains.size();
  const double cut = 2.0 * r_max_ + range_ + skin_;
  int nb[3];
  for (int k = 0; k < 3; ++k)
    {
      const double hk = height(k);
      if (hk < cut)
        throw RunError("periodic cell too thin: height " + std::to_string(hk) + " m along lattice vector " +
                       std::to_string(k) + " is below the interaction cut-off " + std::to_string(cut) +
                       " m (largest diameter + bridge range + skin) with " + std::to_string(grains.size()) +
                       " grains (at most " + std::to_string(max_grains) +
                       " by replication); use more grains or allow more replication");
      nb[k] = static_cast<int>(std::min(64.0, hk / cut)); // in double: height / cut may exceed any int
    }
  const Mat3 hinv = h.inverse();
  std::vector<int> bin_of(n);
  std::vector<int> count(nb[0] * nb[1] * nb[2] + 1, 0);
  std::vector<std::array<int, 3>> coord(n);
  for (std::size_t i = 0; i < n; ++i)
    {
      const Vec3 s = hinv * grains.x[i];
      for (int k = 0; k < 3; ++k)
        coord[i][k] = std::clamp(static_cast<int>(s[k] * nb[k]), 0, nb[k] - 1);
      bin_of[i] = (coord[i][0] * nb[1] + coord[i][1]) * nb[2] + coord[i][2];
      ++count[bin_of[i] + 1];
    }
  std::partial_sum(count.begin(), count.end(), count.begin());
  std::vector<int> sorted(n);
  {
    std::vector<int> fill(count.begin(), count.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      sorted[fill[bin_of[i]]++] = static_cast<int>(i);
  }

  const double extra = range_ + skin_;
  for (std::size_t i = 0; i < n; ++i)
    {
      for (int d0 = -1; d0 <= 1; ++d0)
        for (int d1 = -1; d1 <= 1; ++d1)
          for (int d2 = -1; d2 <= 1; ++d2)
            {
              const int d[3] = {d0, d1, d2};
              int bc[3], sh[3];
              for (int k = 0; k < 3; ++k)
                {
                  const int c = coord[i][k] + d[k];
                  bc[k] = ((c % nb[k]) + nb[k]) % nb[k];
                  sh[k] = (c - bc[k]) / nb[k];
                }
              const int bin = (bc[0] * nb[1] + bc[1]) * nb[2] + bc[2];
              const std::uint8_t shift = static_cast<std::uint8_t>(9 * (sh[0] + 1) + 3 * (sh[1] + 1) + (sh[2] + 1));
              const Vec3 sv = h.col(0) * sh[0] + h.col(1) * sh[1] + h.col(2) * sh[2];
              for (int q = count[bin]; q < count[bin + 1]; ++q)
                {
                  const int j = sorted[q];
                  if (j <= static_cast<int>(i))
                    continue;
                  const Vec3   b   = grains.x[j] + sv - grains.x[i];
                  const double lim = grains.r[i] + grains.r[j] + extra;
                  if (b.squaredNorm() < lim * lim)
                    {
                      Pair P;
                      P.i = static_cast<std::int32_t>(i);
                      P.j = j;
                      P.shift = shift;
                      P.gamma_n = law::normal_damping(material.damping_ratio, grains.m[i], grains.m[j],
                                                      material.normal_stiffness);
                      pairs_.push_back(P);
                    }
                }
            }
    }
  x_at_build_.assign(n, Vec3::Zero());
  max_disp2_  = 0.0;
  h_at_build_ = h;
  near_valid_ = false;
}

double PeriodicCell::unbalanced_force_ratio() const
{
  if (n_contacts_ == 0 || sum_contact_force_ <= 0.0)
    return 0.0;
  return grains.mean_net_force() / (sum_contact_force_ / n_contacts_);
}

double PeriodicCell::kinetic_energy() const { return grains.kinetic_energy(); }

double PeriodicCell::elastic_energy() const
{
  double e = 0.0;
  for (const auto &P : pairs_)
    {
      const double gap = branch(P).norm() - grains.r[P.i] - grains.r[P.j];
      if (gap < 0.0)
        e += 0.5 * material.normal_stiffness * gap * gap;
      // A spring left over from a contact lost since the last step is not stored energy.
      if (material.tangential_law == TangentialLaw::cundall_strack && (P.state & Pair::in_contact))
        e += 0.5 * material.tangential_stiffness * P.u_t.squaredNorm();
    }
  return e;
}

double PeriodicCell::water_in_bridges() const
{
  double v = 0.0;
  for (std::size_t p = 0; p < bridges_.size(); ++p)
    if (pairs_[p].state & Pair::has_bridge)
      v += bridges_[p].volume;
  return v;
}

void PeriodicCell::set_water_content(double w)
{
  if (!(w >= 0.0) || !std::isfinite(w))
    throw InputError("water content = " + std::to_string(w) + " is not allowed: it must be >= 0");
  material.capillary = true;
  if (bridges_.size() != pairs_.size())
    bridges_.assign(pairs_.size(), Bridge{});
  const double total = w * material.density * solid_volume() / material.water_density;
  const bool   already_wet = water.total > 0.0 && water_in_bridges() > 0.0;
  if (already_wet)
    {
      const double scale = total / water.total;
      for (std::size_t p = 0; p < pairs_.size(); ++p)
        if (pairs_[p].state & Pair::has_bridge)
          {
            bridges_[p].volume *= scale;
            refresh_bridge(p);
          }
      water.free *= scale;
      water.share *= scale;
    }
  else
    {
      // Global management of the seed paper: all water over the current contacts, V_b ∝ R_i + R_j.
      double sum_radii = 0.0;
      for (const auto &P : pairs_)
        if (branch(P).norm() <= grains.r[P.i] + grains.r[P.j])
          sum_radii += grains.r[P.i] + grains.r[P.j];
      water.free  = total;
      water.share = sum_radii > 0.0 ? total / sum_radii : 0.0;
      for (std::size_t p = 0; p < pairs_.size(); ++p)
        {
          Pair &P = pairs_[p];
          const double rsum = grains.r[P.i] + grains.r[P.j];
          if (water.share > 0.0 && branch(P).norm() <= rsum)
            {
              bridges_[p].volume = water.share * rsum;
              water.free -= bridges_[p].volume;
              P.state |= Pair::has_bridge;
              refresh_bridge(p);
            }
        }
      if (water.free < 0.0) // round-off of the sum
        water.free = 0.0;
    }
  water.total   = total;
  water.content = w;
  if (w == 0.0)
    {
      for (auto &P : pairs_)
        P.state &= ~Pair::has_bridge;
      water.make_dry();
      material.capillary = false;
      bridges_.clear();
    }
  update_range();
  rebuild_neighbours();
}

void PeriodicCell::refresh_bridge(std::size_t p)
{
  const Pair &P = pairs_[p];
  bridges_[p].law = law::soulie_bridge(grains.r[P.i], grains.r[P.j], bridges_[p].volume,
                                       material.surface_tension, material.contact_angle);
}

} // namespace meniscus::dem
