// The periodic deformable DEM cell: the object every Gauss point owns and `meniscus rve` drives.
//
// Kinematics (as in YADE's Cell, with fluctuations kept apart from the affine field):
//   cell matrix h (columns are the lattice vectors), imposed velocity gradient L:
//     dh/dt = L h,   x_i(t+dt) = A x_i(t) + v_i dt,  A = I + L dt + (L dt)^2 / 2,
//   v_i is the fluctuation of grain i about the affine field L x, omega_i its angular velocity
//   about the cell spin. The same map A moves grains and lattice, so a periodic image
//   x_j + h n stays exactly consistent with its original.
// Time integration: leapfrog (symplectic Euler), forces at x_n and v_{n-1/2}. The co-moving-frame
// terms -L v_i and -L^2 x_i of the fluctuation equation of motion are neglected: they are
// O(I^2) at the inertial numbers I < 1e-2 of quasi-static loading (documented in doc/dem.md).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "dem/pair_laws.h"
#include "dem/types.h"

namespace meniscus::dem
{

enum class TangentialLaw
{
  viscous_coulomb, ///< seed paper eq. 2 (no spring)
  cundall_strack,  ///< incremental spring with Coulomb cap
  /// Not a material's setting: the periodic cell's kernel when friction = 0, where either law
  /// gives zero tangential force, so the spins, springs and torques are left out of it.
  none
};

/// Grain-grain interaction parameters, SI units. Mixed once per scene (one material).
struct Material
{
  double density          = 2600.0;     ///< grain density rho_s [kg/m^3]
  double normal_stiffness = 1e4;        ///< k_n [N/m]
  double damping_ratio    = 0.2154;     ///< zeta of the normal dashpot [-] (e = 0.5)
  double friction         = 0.4;        ///< mu, Coulomb coefficient [-]
  TangentialLaw tangential_law = TangentialLaw::cundall_strack;
  double tangential_stiffness = 2.0 / 7.0 * 1e4; ///< k_t [N/m] (Cundall-Strack)
  double tangential_viscosity = 0.0;    ///< gamma_t [N s/m] (viscous Coulomb)
  bool   capillary        = false;      ///< capillary bridges on/off
  double surface_tension  = 0.073;      ///< gamma [N/m]
  double contact_angle    = 0.0;        ///< theta [rad]
  double water_density    = 1000.0;     ///< rho_w [kg/m^3]
};

/// Refuses (InputError) a time step dt [s] above the stable limit of the viscous friction of
/// eq. 2 (law::viscous_friction_time_step_limit) when `m` uses that law; m_min: the lightest
/// grain [kg]; factor: the time step factor that gave dt, for the message; forcible: the
/// message offers 'force time step'.
void check_viscous_time_step(const Material &m, double dt, double m_min, double factor, bool forcible = false);

/// Refuses (InputError) a near-pair list margin (a fraction of the Verlet skin) that is negative
/// or not finite: the near list of the periodic cell and of the shear box would lose contacts.
void check_near_margin_fraction(double fraction);

/// Grains as structure of arrays; x are Cartesian positions of the representative images.
struct Grains
{
  std::vector<Vec3>   x, v, w, f, t;
  std::vector<double> r, m, inv_m, inv_inertia;

  std::size_t size() const { return r.size(); }
  void        add(const Vec3 &pos, double radius, double density);
  void        clear_motion();
  /// Translational and rotational kinetic energy of the fluctuations [J].
  double      kinetic_energy() const;
  /// Mean magnitude of the net force on a grain [N] (numerator of the unbalanced force ratio).
  double      mean_net_force() const;
  /// Mass of the lightest grain [kg] (it sets every stable time step).
  double      min_mass() const { return *std::min_element(m.begin(), m.end()); }
  /// Renumbers the grains along a Morton (Z-order) curve of the cell with lattice h, so that
  /// grains near in space are near in memory: the pair loop then reads its neighbours from
  /// cache. Only for grains that no pair list refers to yet.
  void        sort_spatially(const Mat3 &h);
};

/// One entry of the Verlet list: a pair (i < j) with the image shift n of j, and its history.
struct Pair
{
  enum : std::uint8_t
  {
    in_contact = 1,
    sliding    = 2,
    has_bridge = 4
  };
  std::int32_t i = 0, j = 0;
  std::uint8_t shift = 13; ///< index of n in {-1,0,1}^3: 9(n0+1) + 3(n1+1) + (n2+1)
  std::uint8_t state = 0;
  double       gamma_n = 0.0; ///< normal damping of this pair [N s/m]
  Vec3         u_t = Vec3::Zero(); ///< Cundall-Strack elastic tangential displacement [m]
};

/// Liquid bridge of pair p (parallel to the pair list; only allocated in wet scenes).
struct Bridge
{
  law::CapillaryBridge law{};
  double               volume = 0.0; ///< [m^3]
};

/// What a bridge formed after wetting receives. At wetting every rule shares the water over the
/// contacts in proportion to R_i + R_j (the seed paper's global management); they differ later.
enum class WaterRule
{
  /// A new contact draws the share q (R_i + R_j) from the free water (the water of broken
  /// bridges) and forms no bridge when that is short: bridge volumes never change.
  free_water = 0,
  /// Every new contact forms a bridge of q (R_i + R_j); at each neighbour-list rebuild the total
  /// water is shared again over all bridges in proportion to R_i + R_j (q = V_w / sum), so the
  /// global, homogeneous distribution holds at all times. The free water is zero after each
  /// redistribution and may be negative (an overdraft of new bridges) between two of them.
  redistribute = 1,
  /// Every new contact forms a bridge of q (R_i + R_j) with the share q of the wetting, whatever
  /// the water balance, and no volume ever changes: the bond volumes stay those of the paper's
  /// distribution while the number of bonds follows the packing. The water is accounted for,
  /// not conserved: the free water (total - in bridges) goes negative as bonds accumulate, and
  /// the water in bridges is reported beside the nominal total. As if each grain's surface film
  /// fed its new contacts; an exploration of how far the bond count z sets the cohesion.
  fixed_share = 2
};

/// How the water volume is shared between bridges. Total water (bridges + free water) is
/// always conserved; see set_water_content().
struct WaterState
{
  double total   = 0.0; ///< V_w = w rho_s V_solid / rho_w [m^3]
  double free    = 0.0; ///< water not in any bridge (returned by broken bridges) [m^3]
  double share   = 0.0; ///< volume per unit (R_i + R_j) given to a bond [m^3/m]
  double content = 0.0; ///< w, mass of water over mass of grains [-]
  std::int64_t formed = 0, ruptured = 0;
  WaterRule rule = WaterRule::free_water;

  /// Back to no water at all; the rule is a setting, not state, and stays.
  void make_dry()
  {
    const WaterRule kept = rule;
    *this = WaterState{};
    rule  = kept;
  }

  /// Whether a new contact of radii sum rsum forms a bridge now.
  bool may_form(double rsum) const
  {
    return share > 0.0 && (rule != WaterRule::free_water || free >= share * rsum);
  }
};

/// WaterRule::redistribute at a rebuild: V_b = V_w (R_i + R_j) / sum (R_i + R_j) over the bridges
/// that exist, their laws refreshed; the free water becomes zero. for_each_bridge(f) calls
/// f(rsum, r1, r2, bridge) for every bridge (r1, r2 the radii the law uses).
template <class ForEachBridge>
void redistribute_water(WaterState &water, const Material &m, ForEachBridge &&for_each_bridge)
{
  double sum = 0.0;
  for_each_bridge([&](double rsum, double, double, Bridge &) { sum += rsum; });
  if (!(sum > 0.0))
    return; // no bridge left: the water is all free, and the share stays as it was
  water.share = water.total / sum;
  for_each_bridge([&](double rsum, double r1, double r2, Bridge &b) {
    b.volume = water.share * rsum;
    b.law    = law::soulie_bridge(r1, r2, b.volume, m.surface_tension, m.contact_angle);
  });
  water.free = 0.0;
}

/// One step of a pair's bridge: it breaks beyond its rupture distance (seed paper eq. 4), its
/// water back to the free water; a pair without one forms one on contact (gap <= 0) when
/// may_bridge and the water rule allow it. r1, r2 are the radii the law uses. Returns whether
/// the pair holds a bridge after the step.
inline bool update_bridge(WaterState &water, const Material &m, std::uint8_t &state, Bridge &b, double gap,
                          double rsum, double r1, double r2, bool may_bridge = true)
{
  if (state & Pair::has_bridge)
    {
      if (gap > b.law.rupture_distance)
        {
          water.free += b.volume;
          b.volume = 0.0;
          state &= ~Pair::has_bridge;
          ++water.ruptured;
        }
    }
  else if (may_bridge && gap <= 0.0 && water.may_form(rsum))
    {
      b.volume = water.share * rsum;
      water.free -= b.volume;
      b.law = law::soulie_bridge(r1, r2, b.volume, m.surface_tension, m.contact_angle);
      state |= Pair::has_bridge;
      ++water.formed;
    }
  return state & Pair::has_bridge;
}

/// Per-phase wall time, accumulated [s].
struct PhaseTimes
{
  double search = 0.0, forces = 0.0, integration = 0.0;
};

class PeriodicCell
{
public:
  Grains     grains;
  Material   material;
  Mat3       h = Mat3::Identity();     ///< lattice vectors as columns [m]
  Mat3       L = Mat3::Zero();         ///< velocity gradient applied in the next step [1/s]
  Mat3       strain = Mat3::Zero();    ///< accumulated small-strain measure, sum sym(L) dt [-]
  double     time   = 0.0;             ///< [s]
  std::int64_t step_count = 0;
  double     dt = 0.0;                 ///< time step [s]
  double     local_damping = 0.0;      ///< Cundall non-viscous damping alpha [-], 0 = off
  double     skin_factor   = 0.15;     ///< Verlet skin as a fraction of the mean diameter [-]
  bool       kinetic_stress = false;   ///< add -sum m v v / V to the stress
  bool       compute_stiffness = true; ///< accumulate contact_stiffness() (needed by servos)
  /// Margin of the near-pair list, as a fraction of the Verlet skin [-]. A step tests for
  /// contact only the list pairs that were within this margin of contact (or bridged) when the
  /// near list was last drawn, and the list is drawn again before an excluded pair could have
  /// closed that margin (the skin's own argument, one level down). About half of a Verlet list
  /// is not in contact, but the gaps of a jammed packing crowd near contact: at 0.25 the scan
  /// keeps 79 % of the list on the throughput benchmark's scene. Which pairs interact does not
  /// change, so results are the same bit for bit at any value >= 0 (0: drawn every step).
  double     near_margin_fraction = 0.25;
  /// Replication of a cell that has become too thin (a setting, not saved with the state).
  /// 0 (the default): a lattice height below the interaction cut-off (largest diameter +
  /// bridge range + skin) is a RunError. Otherwise, while the cell has at most max_grains / 2
  /// grains, a neighbour rebuild that finds such a height doubles the cell along that lattice
  /// vector: each grain gets a copy shifted by the vector, with its velocities, contacts,
  /// springs and bridges. The infinite periodic packing is unchanged, so forces, stress and
  /// network stiffness are too (to round-off), and the water doubles with the solid. A cell
  /// strongly flattened in one direction (a shear band's cell) thus goes on at a higher cost
  /// instead of failing; only the imposed period along the vector is relaxed to twice.
  std::size_t max_grains = 0;
  WaterState water;
  PhaseTimes times;

  /// Stable time step estimate sqrt(m_min / k_n) [s] (the collision time is pi times it).
  double critical_time_step() const;
  /// Sets dt = factor * sqrt(m_min / k_n). A factor above 0.5 is refused unless forced:
  /// leapfrog on the stiffest pair is stable up to 2 sqrt(m_eff/k) but accuracy of dissipation
  /// and of the tangential springs degrades well before.
  void set_time_step_factor(double factor, bool force = false);
  /// Recomputes every pair's normal dashpot gamma_n = 2 zeta sqrt(m_eff k_n) from the grains'
  /// current masses (after the masses were changed, e.g. by mass scaling).
  void refresh_pair_damping();

  /// Prepares pair parameters and the neighbour list. Call after changing grains or material.
  void initialize();

  /// Advances n steps with the current L.
  void run(std::int64_t n);

  double volume() const { return std::abs(h.determinant()); }
  /// Distance between the lattice planes spanned by the two other lattice vectors [m].
  double height(int k) const;
  double solid_volume() const;
  double solid_fraction() const { return solid_volume() / volume(); }

  /// Stress of the last step, tension positive [Pa]: total, contact part, capillary part.
  /// sigma = -(1/V) sum_c f^c (x) l^c over contacts and bridges (Love-Weber), f the force on j,
  /// l = x_j + h n - x_i; plus -(1/V) sum m v (x) v when kinetic_stress is set.
  Mat3 stress() const { return stress_contact_ + stress_capillary_ + stress_kinetic_; }
  const Mat3 &stress_contact() const { return stress_contact_; }
  const Mat3 &stress_capillary() const { return stress_capillary_; }
  /// Instantaneous normal-contact stiffness of the packing over one step, for each symmetric
  /// strain component in Voigt order xx yy zz yz xz xy: (1/V) sum (k_n + gamma_n/dt) |l|^2
  /// (n_a n_b)^2 [Pa]. The dashpot term matters: at servo rates it dominates the response of
  /// the stress to a change of strain rate, and a servo that ignores it oscillates step by step.
  const std::array<double, 6> &contact_stiffness() const { return stiffness_; }

  std::int64_t n_contacts() const { return n_contacts_; }
  std::int64_t n_bridges() const { return n_bridges_; }
  std::int64_t n_sliding() const { return n_sliding_; }
  /// Pairs the last step ran the laws on: contacts and bridges at a distance.
  std::int64_t n_interacting() const { return n_interacting_; }
  std::int64_t n_rebuilds() const { return n_rebuilds_; }
  /// Times the near-pair list was drawn (near_margin_fraction).
  std::int64_t n_near_builds() const { return n_near_builds_; }
  const std::vector<Pair> &pairs() const { return pairs_; }
  const std::vector<Bridge> &bridges() const { return bridges_; }
  /// Image shift vector h n of a pair.
  Vec3 shift_vector(const Pair &p) const;
  /// Branch vector x_j + h n - x_i of a pair.
  Vec3 branch(const Pair &p) const
  {
    return grains.x[p.j] + shift_vector(p) - grains.x[p.i];
  }

  /// Unbalanced force ratio: mean |net force| over mean normal contact force (0 when no contact).
  double unbalanced_force_ratio() const;
  double kinetic_energy() const;
  /// Elastic energy in normal and tangential springs [J].
  double elastic_energy() const;
  /// Total volume of water held in bridges [m^3].
  double water_in_bridges() const;

  /// Water content w = m_w / m_s. Bridges form on every current contact, volume shared in
  /// proportion to R_i + R_j (the seed paper's global management). On a cell that is already
  /// wet, every bridge and the free water are scaled by w_new / w_old (wetting or drying at
  /// the current structure). What later bridges receive is water.rule (WaterRule); broken
  /// bridges give their volume back to the free water. Total water is conserved to round-off.
  void set_water_content(double w);

  /// Re-maps the lattice to a near-orthogonal basis (unimodular change of the columns of h),
  /// wraps positions and rebuilds the neighbour list. Physics is unchanged.
  void rebuild_neighbours();

  /// Largest distance beyond contact at which a pair can interact (bridge rupture) [m].
  double interaction_range() const { return range_; }

  /// Exact state I/O (hexadecimal floats): see doc/formats.md. Throws InputError on a bad file.
  void save(const std::string &filename) const;
  void load(const std::string &filename);
  /// The same state as text; `name` labels errors.
  std::string serialize() const;
  void        deserialize(const std::string &text, const std::string &name);
  /// The same state as serialize() as a binary image appended to `buffer` (native byte order):
  /// for moving cells between MPI ranks and into the checkpoints of the same build, where the
  /// text costs ~1.4 ms to write and ~2.8 ms to read for a dry cell of 400 grains, against
  /// ~0.06 ms for both (benchmarks/run.sh cell_image).
  /// Not a file format: no version, no validation beyond the buffer's length.
  void pack(std::vector<char> &buffer) const;
  /// Reads an image written by pack() from `buffer` at `position` and advances `position` past
  /// it; the cell is then what deserialize() makes of serialize()'s text. Throws InputError if
  /// the buffer ends early.
  void unpack(const std::vector<char> &buffer, std::size_t &position);

private:
  template <TangentialLaw law, bool wet>
  void compute_forces();
  void integrate();
  template <bool damped, bool kinetic>
  void integrate_grains(const Mat3 &A);
  bool needs_rebuild() const;
  void build_list();
  /// Draws near_ from the Verlet list at the current positions; clears the state of the pairs
  /// left out (none of them touches, as the contact test of the step would have found).
  template <bool wet>
  void build_near_list();
  bool near_list_expired() const;
  /// Doubles the cell along a lattice vector whose height is below the cut-off while
  /// max_grains allows it; remap_pairs(n_old, axis) re-expresses the pair history.
  template <class RemapPairs>
  void replicate_if_thin(RemapPairs &&remap_pairs);
  void update_range();
  void refresh_bridge(std::size_t p);
  /// shift_table_ from the current h: the image shift vector h n of each of the 27 shifts.
  void refresh_shift_table();

  std::vector<Pair>   pairs_;
  std::vector<std::uint32_t> active_; ///< scratch: the list pairs that interact this step
  std::vector<double>        chunk_columns_; ///< scratch: their branch vectors and radii (by columns)
  /// Indices of the list pairs within the near margin of contact, or bridged, in list order.
  std::vector<std::uint32_t> near_;
  bool                near_valid_    = false; ///< false: draw near_ before the next step
  Mat3                h_at_near_     = Mat3::Identity();
  double              near_disp_     = 0.0; ///< bound on any grain's fluctuating motion since [m]
  double              near_reach_    = 0.0; ///< largest distance of a pair left out [m]
  double              near_margin_   = 0.0; ///< the margin it was drawn with [m]
  std::vector<Bridge> bridges_;
  std::vector<Vec3>   x_at_build_;
  Mat3                h_at_build_ = Mat3::Identity();
  double              max_disp2_  = 0.0;
  double              range_      = 0.0;
  double              skin_       = 0.0;
  double              r_max_      = 0.0;
  double              zeta_cached_ = 0.0;
  Mat3                stress_contact_   = Mat3::Zero();
  Mat3                stress_capillary_ = Mat3::Zero();
  Mat3                stress_kinetic_   = Mat3::Zero();
  std::array<double, 6> stiffness_{};
  double              sum_contact_force_ = 0.0;
  std::int64_t        n_contacts_ = 0, n_bridges_ = 0, n_sliding_ = 0, n_rebuilds_ = 0, n_interacting_ = 0,
                      n_near_builds_ = 0;
  std::array<Vec3, 27> shift_table_;
};

} // namespace meniscus::dem
