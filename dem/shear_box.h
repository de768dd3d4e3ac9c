// A wall-bounded direct shear box (Casagrande type) of the seed paper, section 3.1: grains under
// gravity in a box of rigid planar walls; the lower half is fixed, the upper half is driven
// horizontally at constant velocity, a top plate applies the normal stress as a dead weight and
// is free to move vertically (no rotation).
//
// Frame: x is the shear direction, z points up (gravity -z), y is out of plane.
//
// Out-of-plane boundaries: PERIODIC in y. Why: in the paper's box the shear plane is wide
// compared with the grains; with the 7307 grains of the simulation the box is only ~24 grain
// diameters wide, and side walls parallel to the shear would carry a silo-like share of the
// vertical load and add a wall friction to F that is not the material's strength. A periodic y
// keeps the walls that matter (the frames that push the sample along x, the bottom, the plate)
// and removes the ones that only bias tau = F/S at this small size.
//
// Walls are segments in the xz-plane extruded along y (infinite in y), each with an inward
// normal. A grain-wall pair is treated as a grain-grain pair whose partner has infinite radius
// and infinite mass: same normal law (eq. 1), same tangential law, friction `wall_friction`,
// capillary bridges optional (`wall_bridges`). The frames have a horizontal flange at the
// shear plane (their thickness in a real box) so that no grain escapes through the gap that
// opens between the lower and upper frames while the upper half moves.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "dem/cell.h"
#include "dem/packing.h"

namespace meniscus::dem
{
/// A planar wall: the segment p0-p1 of the xz-plane (y ignored), extruded along y.
struct BoxWall
{
  enum Group : std::uint8_t
  {
    lower = 0, ///< fixed half of the box
    upper = 1, ///< half driven at the shear velocity
    plate = 2  ///< top plate: shear velocity in x, free in z
  };
  Vec3 p0 = Vec3::Zero(), p1 = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ(); ///< unit, pointing into the sample
  /// An end that meets another wall at an edge: one of the two walls must own the edge, or a
  /// grain touching it would feel it twice. A non-owned end limits the wall to the grains whose
  /// centre projects inside it.
  bool owns_end0 = false, owns_end1 = false;
  Group group = lower;
};

/// A grain-grain (wall < 0) or grain-wall (wall >= 0, the grain is j) interacting pair.
struct BoxPair
{
  std::int32_t i = 0, j = 0; ///< grains (i unused for wall pairs)
  std::int32_t wall = -1;
  std::uint8_t state = 0;    ///< Pair::in_contact | Pair::sliding | Pair::has_bridge
  double       gamma_n = 0.0;
  Vec3         u_t = Vec3::Zero();
  Bridge       bridge;
};

/// Which pairs receive a bridge when the sample is wetted (set_water_content).
enum class WettingReach
{
  /// The seed paper: the contacts (delta_n <= 0) only.
  contacts = 0,
  /// Also every grain pair whose gap is below the rupture distance of the bridge it would get,
  /// (1 + theta/2) (q (R_i + R_j))^(1/3), with q the share that puts all the water on that set
  /// (a fixed point: more pairs, smaller q, shorter reach). An exploration, not the paper's
  /// protocol: the largest number of bonds the water can hold at the wetted structure (what
  /// Richefeu et al. call the maximum number density of liquid bonds).
  rupture_distance = 1
};

class ShearBox
{
public:
  Grains   grains;
  Material material;
  double   wall_friction = 0.4;  ///< Coulomb coefficient of grain-wall contacts [-]
  bool     wall_bridges  = false; ///< capillary bridges between grains and walls
  double   length = 0.04;        ///< box length along the shear direction x [m]
  double   width  = 0.04;        ///< period along y [m]
  double   split  = 0.01;        ///< height of the shear plane (top of the lower frame) [m]
  double   flange = 0.01;        ///< horizontal extent of the frames' flanges [m] (> travel)
  double   displacement = 0.0;   ///< horizontal displacement of the upper half u [m]
  double   shear_velocity = 0.0; ///< du/dt [m/s]
  double   plate_z = 0.02, plate_vz = 0.0; ///< top plate height [m] and vertical velocity [m/s]
  double   plate_load = 0.0;     ///< downward force applied to the plate [N]
  double   plate_mass = 1.0;     ///< [kg]
  bool     plate_fixed = false;  ///< hold the plate (vz = 0) whatever the forces
  Vec3     gravity = Vec3(0.0, 0.0, -9.81); ///< [m/s^2]
  double   dt = 0.0;             ///< [s]
  double   time = 0.0;           ///< [s]
  std::int64_t step_count = 0;
  double   local_damping = 0.0;  ///< Cundall non-viscous damping alpha [-] (preparation only)
  double   skin_factor = 0.15;   ///< Verlet skin / mean diameter [-]
  /// Margin of the near-pair list, as a fraction of the Verlet skin [-], finite and >= 0. A
  /// step visits only the grain pairs that were within this margin of contact, or bridged, when
  /// the near list was last drawn (and every wall pair); the list is drawn again before an
  /// excluded pair could touch. The Verlet list's cut-off also covers the bridges' reach, which
  /// only bridged pairs use: about half of a wet list is out of reach. Any margin gives the same
  /// results bit for bit.
  double   near_margin_fraction = 0.25;
  WaterState water;
  WettingReach wetting = WettingReach::contacts; ///< pairs bridged by set_water_content()
  PhaseTimes times;

  /// dt = factor sqrt(m_min / k_n); factor in (0, 0.5] (the periodic cell's limit).
  void set_time_step_factor(double factor);
  /// Builds pair parameters and the neighbour lists. Call after changing grains or material.
  void initialize();
  void run(std::int64_t n);

  /// The current walls (they move with displacement and plate_z).
  std::vector<BoxWall> walls() const;
  double area() const { return length * width; }
  double solid_volume() const;
  /// Solid volume over the volume under the plate, length x width x plate_z [-].
  double solid_fraction() const;

  /// Horizontal force that drives the upper half (frames and plate) divided by the area S,
  /// tau = F/S, soil-mechanics sign (positive resisting the shear) [Pa].
  double shear_stress() const;
  /// The same from the reaction of the fixed lower half [Pa] (equal to shear_stress() on
  /// average in a steady state; their difference is the inertia of the sample).
  double shear_stress_lower() const;
  /// Vertical force of the grains on the plate, upward positive [N].
  double plate_force() const { return wall_force_[plate_index].z(); }
  /// Weight of the grains whose centre lies above the shear plane [N].
  double weight_above_split() const;
  /// Normal stress on the shear plane, compression positive: (plate load + weight of the
  /// grains above the plane) / S, as in the paper's sigma = g (m_N / S + rho h) [Pa].
  double normal_stress() const { return (plate_load + weight_above_split()) / area(); }
  /// Normal stress transmitted across the shear plane, from the vertical equilibrium of the
  /// upper body (plate + upper frames + grains above the plane): (force of the grains on the
  /// plate + their weight above the plane + the vertical forces of the grains on the upper
  /// frames' faces) / S, compression positive [Pa]. Differs from normal_stress() by the wall
  /// friction on the upper frames (a silo effect, or a drag when the sample dilates) and the
  /// grains' inertia.
  double normal_stress_on_plane() const;
  /// Net force exerted by the grains on each wall, in walls() order [N].
  const std::vector<Vec3> &wall_forces() const { return wall_force_; }

  std::int64_t n_contacts() const { return n_contacts_; }      ///< grain-grain
  std::int64_t n_wall_contacts() const { return n_wall_contacts_; }
  std::int64_t n_bridges() const { return n_bridges_; }        ///< grain-grain
  std::int64_t n_wall_bridges() const { return n_wall_bridges_; }
  std::int64_t n_rebuilds() const { return n_rebuilds_; }
  std::int64_t n_near_builds() const { return n_near_builds_; } ///< times near_ was drawn
  std::size_t  n_near_pairs() const { return near_.size(); }    ///< pairs the last step visited
  const std::vector<BoxPair> &pairs() const { return pairs_; }
  double unbalanced_force_ratio() const;
  double kinetic_energy() const;
  double max_grain_speed() const;
  double water_in_bridges() const;
  /// Branch vector x_j - x_i of a grain pair, minimum image along y [m].
  Vec3 branch(const BoxPair &p) const;

  /// Global water rule of the seed paper (the periodic cell's rule, walls added): the volume
  /// V_w = w rho_s V_solid / rho_w is shared over the current contacts in proportion to
  /// R_i + R_j; a grain-wall contact counts as 2 R_i (the wall is the grain's mirror image).
  /// What later bridges receive is water.rule (WaterRule); broken bridges return their water.
  /// Total water is conserved. `wetting` can extend the first sharing to pairs at a distance.
  void set_water_content(double w);

  /// Exact sample I/O (hexadecimal floats): grains (x, v, omega, r) and the box state.
  /// Contact histories are not saved: a loaded sample is relaxed before it is sheared. Loading
  /// renumbers the grains along a Morton curve of the box (the pair loop's memory order), so
  /// grain k of a file saved after a load need not be grain k of the file loaded.
  void save_sample(const std::string &path) const;
  void load_sample(const std::string &path);

  static constexpr int plate_index = 7;

private:
  template <TangentialLaw law, bool wet>
  void compute_forces();
  void integrate();
  bool needs_rebuild() const;
  void rebuild();
  /// Draws near_ from the pair list at the current positions; clears the state of the grain
  /// pairs it leaves out (apart and unbridged: what the step's contact test would do).
  void build_near_list();
  bool near_list_expired() const;
  void update_range();
  /// Radii of a bond as the bridge law takes them (R1, R2); a wall bond is the grain's own
  /// radius twice (the wall is its mirror image), so R1 + R2 is the share's weight R_i + R_j.
  std::pair<double, double> bond_radii(const BoxPair &P) const;

  std::vector<BoxPair> pairs_;      ///< grain-grain pairs first, then grain-wall pairs
  std::size_t          n_grain_pairs_ = 0;
  /// Indices of the pairs a step visits (near_margin_fraction), in list order.
  std::vector<std::uint32_t> near_;
  bool   near_valid_  = false;
  double near_disp_   = 0.0; ///< bound on any grain's motion since near_ was drawn [m]
  double near_margin_ = 0.0; ///< the margin it was drawn with [m]
  std::int64_t n_near_builds_ = 0;
  std::vector<Vec3>    disp_since_build_;
  std::vector<Vec3>    wall_force_ = std::vector<Vec3>(8, Vec3::Zero());
  double max_disp2_ = 0.0, wall_disp_ = 0.0, range_ = 0.0, skin_ = 0.0, r_max_ = 0.0;
  std::int64_t n_contacts_ = 0, n_wall_contacts_ = 0, n_bridges_ = 0, n_wall_bridges_ = 0;
  std::int64_t n_rebuilds_ = 0;
  double sum_contact_force_ = 0.0;
  double u_at_build_ = 0.0, plate_at_build_ = 0.0;
};

/// Micromechanical measures of a region (seed paper eq. 5 and physics notes section 4).
struct BoxMicro
{
  std::int64_t n_grains = 0;
  double d_mean = 0.0;         ///< number-mean diameter <D> [m]
  double s = 0.0;              ///< <D>^3 / <D^3> [-]
  double solid_fraction = 0.0; ///< [-]
  double z = 0.0;              ///< grain-grain liquid bonds per grain (distant bridges count) [-]
  double coordination = 0.0;   ///< grain-grain contacts per grain [-]
  double kappa = 0.0;          ///< mean of (pi/2) gamma (exp B + C) over the bonds [N/m]
  /// Mean over the bonds of f_c(delta_n) / f_c(0): the share of its contact force that a bond
  /// pulls with at its current gap (1 in contact; eq. 5 counts every bond at 1) [-].
  double bond_force_fraction = 0.0;
  double bonds_in_contact = 0.0; ///< share of the bonds whose grains touch [-]
  /// Eq. 5 without its macroscopic friction: c_th / tan(phi) = (3/(2 pi)) kappa s phi z / <D>.
  double c_th_over_tan_phi = 0.0; ///< [Pa]
};

/// Whole sample: every grain; phi is the interior solid fraction (see shear_box.cc).
BoxMicro sample_micro(const ShearBox &box);
/// Shear zone: grains whose centre lies within half_thickness of the shear plane and away
/// (by one largest diameter) from the frames.
BoxMicro shear_zone_micro(const ShearBox &box, double half_thickness);

/// Random non-overlapping grains (placed largest first, then numbered along a Morton curve) in
/// x in [0, length], y in [0, width), z in [0, height], at rest. Throws RunError when they do not fit.
void fill_box_randomly(ShearBox &box, const std::vector<double> &diameters, double height,
                       std::uint64_t seed);

/// One direct shear test, as `meniscus shear-box` runs it. SI units; stresses compression
/// positive (soil mechanics).
struct ShearTestSpec
{
  Material      material;            ///< grain-grain laws (friction = the grain friction)
  double        wall_friction = 0.3; ///< [-]
  bool          wall_bridges  = false;
  std::size_t   n_grains = 7307;
  SizeSpec      sizes;               ///< grain diameters
  std::uint64_t seed = 1;
  double length = 0.04, width = 0.04; ///< box length (x, shear) and y period [m]
  /// Nominal solid fraction that sets the box height H = V_solid / (phi L W) [-].
  double nominal_solid_fraction = 0.6;
  double gas_solid_fraction     = 0.25;  ///< of the random gas the grains are dropped from [-]
  double preparation_friction   = 0.3;   ///< grain friction while depositing [-]
  double preparation_stress     = 100.0; ///< plate stress during deposition [Pa]
  double preparation_damping    = 0.2;   ///< Cundall local damping while depositing [-]
  double time_step_factor = 0.3;         ///< dt = factor sqrt(m_min/k_n) [-]
  double skin_factor      = 0.15;        ///< Verlet skin / <D> [-]
  double normal_stress    = 300.0;       ///< sigma_n on the shear plane (plate + grains above) [Pa]
  double water_content    = 0.0;         ///< w [-]
  WaterRule water_rule    = WaterRule::free_water; ///< what bridges formed after wetting receive
  WettingReach wetting    = WettingReach::contacts; ///< which pairs are bridged at wetting
  double shear_velocity   = 0.0049;      ///< [m/s]
  double travel           = 0.003;       ///< horizontal displacement at the end [m]
  double residual_from    = 0.5;         ///< residual window: u in [residual_from travel, travel] [-]
  double zone_half_thickness = 0.004;    ///< half thickness of the measured shear zone [m]
  double relax_ufr        = 0.02;        ///< equilibrium before shearing: unbalanced force ratio [-]
  std::int64_t max_relax_steps = 10000;  ///< per relaxation (dry load, then wet) [steps]
  std::int64_t max_preparation_steps = 400000;
  std::string  sample_in, sample_out;    ///< load a prepared sample / save the prepared one
  std::string  sheared_sample_out;       ///< save the sample at the end of shearing (empty: not)
  std::string  history_csv;              ///< empty: no CSV
  std::int64_t output_interval = 200;    ///< steps per CSV row (values averaged over them)
  bool         progress = false;
};

struct ShearTestResult
{
  double box_height_nominal = 0.0; ///< H = V_solid / (phi L W) [m]
  double sample_height = 0.0;      ///< plate height before shearing [m]
  double split = 0.0;              ///< height of the shear plane [m]
  double box_solid_fraction = 0.0; ///< V_solid / (L W plate_z) before shearing [-]
  double plate_stress = 0.0;       ///< plate load / S [Pa]
  double normal_stress = 0.0;      ///< sigma_n on the shear plane, mean over the window [Pa]
  double normal_stress_on_plane = 0.0; ///< ShearBox::normal_stress_on_plane(), window mean [Pa]
  double residual_shear_stress = 0.0;     ///< mean tau over the window [Pa]
  double residual_shear_stress_std = 0.0; ///< std of the row-averaged tau in the window [Pa]
  double residual_shear_stress_lower = 0.0; ///< the same from the lower half's reaction [Pa]
  double peak_shear_stress = 0.0;  ///< largest row-averaged tau [Pa]
  double plate_rise = 0.0;         ///< plate displacement at the end, up positive [m]
  double inertial_number = 0.0;    ///< (V / 2 h_zone) <D> sqrt(rho_s / sigma_n) [-]
  double stiffness_number = 0.0;   ///< k_n / (sigma_n <D>) [-]
  double time_step = 0.0;          ///< [s]
  std::int64_t steps = 0, shear_steps = 0;
  double wall_s = 0.0, preparation_wall_s = 0.0;
  bool   nan_seen = false;
  BoxMicro sample_at_wetting, sample_end, zone_end;
  WaterState water;
};

/// Deposition under gravity: a random gas in a tall box, grains and a dead-weight plate fall
/// together with the preparation friction until equilibrium; the shear plane is then put at
/// half the sample height.
void prepare_sample(ShearBox &box, const ShearTestSpec &spec);
/// Prepares (or loads), loads to sigma_n, wets, relaxes and shears; writes the CSV.
ShearTestResult run_shear_test(const ShearTestSpec &spec);
/// Columns of the history CSV (name [unit]).
std::vector<std::string> shear_history_columns();
} // namespace meniscus::dem
