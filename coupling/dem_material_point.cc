#include "coupling/dem_material_point.h"

#include <algorithm>
#include <cmath>

#include "dem/packing.h"
#include "dem/vtk.h"
#include "fem/materials.h"

namespace meniscus::coupling
{
DemUpdateStats &dem_update_stats()
{
  static DemUpdateStats stats;
  return stats;
}

namespace
{
/// Adds to the process's DemUpdateStats from any thread.
template <class Record>
void record(Record &&add)
{
  DemUpdateStats &stats = dem_update_stats();
  const std::lock_guard<std::mutex> lock(stats.mutex);
  add(stats);
}
} // namespace

dem::Mat3 to_eigen(const fem::Tensor<2, 3> &t)
{
  dem::Mat3 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      m(i, j) = t[i][j];
  return m;
}

fem::SymmetricTensor<2, 3> to_symmetric_tensor(const dem::Mat3 &m)
{
  fem::SymmetricTensor<2, 3> s;
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j)
      s[i][j] = 0.5 * (m(i, j) + m(j, i));
  return s;
}

fem::SymmetricTensor<4, 3> to_symmetric_tensor(const dem::Mat6 &c)
{
  fem::SymmetricTensor<4, 3> t;
  for (int p = 0; p < 6; ++p)
    for (int q = 0; q < 6; ++q)
      t[dem::voigt_i[p]][dem::voigt_j[p]][dem::voigt_i[q]][dem::voigt_j[q]] = c(p, q) / (q < 3 ? 1.0 : 2.0);
  return t;
}

namespace
{
dem::Mat3 symmetric_part(const dem::Mat3 &m)
{
  return 0.5 * (m + m.transpose());
}

/// The components of m in Voigt order (xx yy zz yz xz xy; the upper triangle, tensor shears).
dem::Vec6 voigt(const dem::Mat3 &m)
{
  dem::Vec6 v;
  for (int p = 0; p < 6; ++p)
    v[p] = m(dem::voigt_i[p], dem::voigt_j[p]);
  return v;
}

double largest_strain(const dem::Mat3 &d)
{
  return symmetric_part(d).cwiseAbs().maxCoeff();
}

/// sigma + C : sym(d). The Voigt tangent acts on tensor shear strains (dem/homogenization.h),
/// so the shear components enter as they are, not doubled.
dem::Mat3 plus_tangent(const dem::HomogenizedResponse &r, const dem::Mat3 &d)
{
  const dem::Vec6 ds = r.tangent * voigt(symmetric_part(d));
  dem::Mat3 s = r.stress;
  for (int p = 0; p < 6; ++p)
    {
      s(dem::voigt_i[p], dem::voigt_j[p]) += ds[p];
      if (p >= 3)
        s(dem::voigt_j[p], dem::voigt_i[p]) += ds[p];
    }
  return s;
}
} // namespace

DemMaterialPoint::DemMaterialPoint(std::shared_ptr<const DemPointSettings> settings, dem::PeriodicCell cell,
                                   std::function<double(double)> water_content_at)
  : settings_(std::move(settings)), water_content_at_(std::move(water_content_at)), committed_(std::move(cell))
{
  set_time(0.0);
  // The committed response describes the state as given: its stress and network tangent.
  committed_response_.stress  = symmetric_part(committed_.stress());
  committed_response_.tangent = dem::network_stiffness(committed_);
  cell_response_              = committed_response_;
}

dem::Mat3 DemMaterialPoint::from_cell(const dem::Mat3 &h) const
{
  return h + pending_ + h * pending_;
}

dem::Mat3 DemMaterialPoint::tangent_prediction(const dem::Mat3 &G) const
{
  return plus_tangent(cell_response_, G);
}

bool DemMaterialPoint::estimate_within_tolerance(const dem::Mat3 &G) const
{
  // Before the point's first DEM answer the rate is infinite (the prepared cell's tangent is
  // the unrelaxed network stiffness, much stiffer than the response it would stand for), and
  // inf * e, or NaN at e = 0, never passes.
  return !cell_response_.fallback && indicator_rate_ * largest_strain(G) <= settings_->skip_error_tolerance;
}

bool DemMaterialPoint::skip_gate_open(const dem::Mat3 &G) const
{
  const DemPointSettings &s = *settings_;
  if (!(s.skip_strain_tolerance > 0.0))
    return false; // off: nothing to evaluate
  return largest_strain(G) <= s.skip_strain_tolerance && estimate_within_tolerance(G);
}

double DemMaterialPoint::mobilisation(const dem::Mat3 &stress) const
{
  return fem::mohr_coulomb_mobilisation(to_symmetric_tensor(stress), settings_->surrogate_cohesion,
                                        settings_->surrogate_friction_angle);
}

bool DemMaterialPoint::surrogate_gate_open(const dem::Mat3 &G) const
{
  const DemPointSettings &s = *settings_;
  if (!(s.surrogate_yield_ratio > 0.0))
    return false;
  // The surrogate's elasticity is the cell's tangent, so its answer is held to the same error
  // estimate as the strain gate's; what it lifts is the strain limit, far from failure. The
  // DEM state itself is tested too: a cell that has already mobilised its strength is not
  // described by an elastic surrogate, whatever the step asks of it.
  return estimate_within_tolerance(G) && mobilisation(cell_response_.stress) <= s.surrogate_yield_ratio &&
         mobilisation(tangent_prediction(G)) <= s.surrogate_yield_ratio;
}

void DemMaterialPoint::set_trial_without_dem(const dem::HomogenizedResponse &response, double alpha,
                                             const dem::Mat3 &h, bool is_committed, bool approximate)
{
  trial_response_     = response;
  trial_alpha_        = alpha;
  trial_H_            = h;
  trial_ok_           = true;
  trial_is_committed_ = is_committed;
  trial_approximate_  = approximate;
  trial_skipped_      = false;
  trial_forced_recheck_ = false;
  trial_time_         = time_;
}

void DemMaterialPoint::set_time(double t)
{
  time_ = t;
  if (water_content_at_)
    water_at_time_ = water_content_at_(t);
}

double DemMaterialPoint::target_water_content() const
{
  if (!water_content_at_)
    return committed_.water.content;
  const double w = water_at_time_;
  if (!(w >= 0.0 && w <= 1.0))
    throw dem::InputError("subsection 'DEM cells': water content evaluates to " + std::to_string(w) +
                          " at a Gauss point at pseudo-time t = " + std::to_string(time_) +
                          "; allowed: 0 <= w <= 1");
  return w;
}

dem::PeriodicCell DemMaterialPoint::trial_start(double w) const
{
  dem::PeriodicCell c = committed_;
  if (w != c.water.content)
    c.set_water_content(w);
  return c;
}

fem::MaterialResponse DemMaterialPoint::update(const fem::Tensor<2, 3> &H)
{
  const dem::Mat3 h = to_eigen(H);
  // A wetting or drying stage: the committed state is no longer the answer to a zero increment.
  const double w_target      = target_water_content();
  const bool   water_changes = w_target != committed_.water.content;
  const auto answer = [this]() -> fem::MaterialResponse {
    return {to_symmetric_tensor(trial_response_.stress), to_symmetric_tensor(trial_response_.tangent)};
  };
  if (settings_->reuse_unchanged_increment)
    {
      // Bitwise comparison on purpose: only an identical increment has an identical answer.
      const bool same_as_trial = trial_ok_ && !trial_approximate_ && h == trial_H_ && trial_time_ == time_;
      if (same_as_trial)
        {
          ++n_reused_;
          record([](DemUpdateStats &st) { ++st.reused; });
          return answer();
        }
      if (h.isZero(0.0) && !water_changes)
        {
          set_trial_without_dem(committed_response_, committed_alpha_, h, true, false);
          trial_wall_ = 0.0;
          ++n_reused_;
          record([](DemUpdateStats &st) { ++st.reused; });
          return answer();
        }
    }
  const bool exact_is_current = exact_ok_ && exact_time_ == time_;
  if (settings_->reuse_unchanged_increment && exact_is_current && h == exact_H_)
    {
      // Back to the increment of the last DEM answer (a re-check after tangent answers).
      set_trial_without_dem(exact_response_, exact_alpha_, h, false, false);
      ++n_reused_;
      record([](DemUpdateStats &st) { ++st.reused; });
      return answer();
    }
  const dem::Mat3 G = from_cell(h);
  const bool strain_gate    = !water_changes && skip_gate_open(G);
  const bool surrogate_gate = !water_changes && !strain_gate && surrogate_gate_open(G);
  const bool gate_open      = strain_gate || surrogate_gate;
  // Once a point has run the DEM in a step it keeps doing so in that step: a material that
  // switches between tangent and DEM answers from one iteration to the next stalls Newton.
  if (gate_open && skipped_in_a_row_ < settings_->max_skipped_steps && !ran_dem_this_step_)
    {
      dem::HomogenizedResponse r = cell_response_;
      r.stress      = tangent_prediction(G);
      r.steps       = 0;
      r.relax_steps = 0;
      set_trial_without_dem(r, committed_alpha_, h, false, false);
      trial_skipped_ = true;
      trial_wall_    = 0.0;
      record([&](DemUpdateStats &st) {
        ++st.skipping_answers;
        if (surrogate_gate)
          ++st.surrogate_answers;
      });
      return answer();
    }
  if (settings_->tangent_answer_tolerance > 0.0 && !exact_only_ && exact_is_current &&
      largest_strain(h - exact_H_) <= settings_->tangent_answer_tolerance)
    {
      dem::HomogenizedResponse r = exact_response_;
      r.stress = plus_tangent(exact_response_, h - exact_H_);
      r.steps  = 0;
      set_trial_without_dem(r, exact_alpha_, h, false, true);
      ++n_tangent_answers_;
      record([](DemUpdateStats &st) { ++st.tangent_answers; });
      return answer();
    }

  const auto t0 = std::chrono::steady_clock::now();
  // Until the cell has answered, the point has no trial state: a failure leaves none behind
  // that a later commit() or a repeated increment could take for an answer.
  trial_ok_ = false;
  // A cell that cannot take the increment fails this trial, not the run.
  const auto run_cell = [this](dem::PeriodicCell &cell, const dem::Mat3 &g, const char *what) {
    try
      {
        const auto r = dem::apply_increment(cell, g, settings_->homogenization);
        step_dem_work_ += static_cast<double>(r.steps) *
                          static_cast<double>(cell.grains.size() + cell.n_interacting());
        return r;
      }
    catch (const dem::RunError &e)
      {
        throw fem::TrialStateError(std::string("(") + what + ") " + e.what());
      }
  };
  trial_          = trial_start(w_target);
  trial_response_ = run_cell(trial_, G, "DEM cell");
  if (settings_->tangent == TangentKind::perturbation && !trial_response_.fallback)
    {
      // Column q of the tangent: stress change of the committed cell under H + e_q, where e_q
      // is a small symmetric strain, against the same path without it.
      dem::Mat6 C;
      for (int q = 0; q < 6; ++q)
        {
          dem::Mat3 e = dem::Mat3::Zero();
          const int i = dem::voigt_i[q], j = dem::voigt_j[q];
          e(i, j) += 0.5 * settings_->perturbation;
          e(j, i) += 0.5 * settings_->perturbation;
          dem::PeriodicCell probe = trial_start(w_target);
          const auto r = run_cell(probe, G + e, "DEM cell, tangent probe");
          const dem::Mat3 ds = r.stress - trial_response_.stress;
          for (int p = 0; p < 6; ++p)
            C(p, q) = ds(dem::voigt_i[p], dem::voigt_j[p]) / (settings_->perturbation * (q < 3 ? 1.0 : 0.5));
        }
      trial_response_.tangent = C;
    }
  trial_alpha_ = committed_alpha_;
  if (settings_->tangent == TangentKind::secant && !trial_response_.fallback)
    trial_response_.tangent =
      dem::secant_update(trial_response_.tangent, voigt(symmetric_part(G)),
                         voigt(symmetric_part(trial_response_.stress - cell_response_.stress)));
  if (settings_->tangent == TangentKind::scaled_network && !trial_response_.fallback)
    {
      const dem::Vec6 e  = voigt(symmetric_part(G));
      const dem::Vec6 ds = voigt(trial_response_.stress - cell_response_.stress);
      const dem::Vec6 We = dem::energy_weighted(e);
      const double predicted = We.dot(trial_response_.tangent * e);
      const double measured  = We.dot(ds);
      // Below ~1e-7 strain the measured change is DEM noise: keep the committed ratio.
      if (e.norm() > 1e-7 && predicted > 0.0)
        trial_alpha_ = std::clamp(measured / predicted, 0.02, 1.0);
      trial_response_.tangent *= trial_alpha_;
    }
  // The network tangent was checked in apply_increment; the probes and the secant correction
  // come after it, and the FE side must never see a singular or NaN operator either way.
  dem::guard_tangent(trial_response_, settings_->homogenization.fallback_modulus);
  trial_ok_           = true;
  trial_is_committed_ = false;
  trial_approximate_  = false;
  trial_skipped_      = false;
  // Only the count stopped this step from being skipped: its DEM answer measures what one
  // more skipped answer would have missed.
  trial_forced_recheck_ = gate_open && skipped_in_a_row_ >= settings_->max_skipped_steps;
  ran_dem_this_step_    = true;
  trial_H_            = h;
  trial_time_         = time_;
  trial_wall_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  step_dem_wall_ += trial_wall_;
  ++n_dem_runs_;
  if (settings_->tangent_answer_tolerance > 0.0)
    {
      exact_H_        = h;
      exact_response_ = trial_response_;
      exact_alpha_    = trial_alpha_;
      exact_time_     = time_;
      exact_ok_       = true;
    }
  record([this](DemUpdateStats &st) {
    st.wall_s.push_back(trial_wall_);
    st.steps.push_back(static_cast<double>(trial_response_.steps));
    st.relax_steps.push_back(static_cast<double>(trial_response_.relax_steps));
    st.unrelaxed += trial_response_.relaxed ? 0 : 1;
    st.largest_cell_grains = std::max(st.largest_cell_grains, trial_.grains.size());
  });
  return answer();
}

void DemMaterialPoint::commit()
{
  committed_cost_ = step_dem_wall_;
  step_dem_wall_  = 0.0;
  committed_work_ = step_dem_work_;
  step_dem_work_  = 0.0;
  exact_ok_       = false;
  ran_dem_this_step_ = false;
  if (!trial_ok_)
    return; // nothing tried since the last commit: the state stays
  if (trial_approximate_)
    throw std::logic_error("DEM material point: commit() of an answer from the tangent; the problem "
                           "must re-assemble with set_exact(true) before committing");
  trial_ok_ = false;
  if (trial_is_committed_)
    return; // the zero increment reused the committed state
  const dem::Mat3 G = from_cell(trial_H_);
  if (trial_skipped_)
    {
      // The cell stays where it was; the next DEM run drives it through all of G.
      pending_            = G;
      committed_response_ = trial_response_;
      committed_wall_     = 0.0;
      ++skipped_in_a_row_;
      ++n_skipped_steps_;
      ++dem_update_stats().skipped_steps;
      return;
    }
  // Symmetric parts: the stress the FEM receives (the Love-Weber sum of a sliding packing
  // is not exactly symmetric).
  const dem::Mat3 sigma = symmetric_part(trial_response_.stress);
  indicator_ = (sigma - symmetric_part(tangent_prediction(G))).norm() / std::max(sigma.norm(), 1.0);
  // The miss of a linear prediction grows with the strain it spans: per unit strain, it
  // estimates the error of answering a strain e from the tangent as indicator_rate_ * e.
  indicator_rate_ = indicator_ / std::max(largest_strain(G), 1e-12);
  if (skipped_in_a_row_ > 0)
    {
      ++dem_update_stats().rechecks;
      // A forced re-check is a step that would have been skipped but for the count: its miss
      // is the error a skipped answer would have had there. A re-check because the strain or
      // the estimate grew is a step that was not going to be skipped: it says nothing of them.
      if (trial_forced_recheck_)
        dem_update_stats().recheck_errors.push_back(indicator_);
    }
  skipped_in_a_row_   = 0;
  pending_.setZero();
  committed_          = std::move(trial_);
  committed_response_ = trial_response_;
  cell_response_      = trial_response_;
  committed_wall_     = trial_wall_;
  committed_alpha_    = trial_alpha_;
}

void DemMaterialPoint::rollback()
{
  // The work of an abandoned step is still work this point costs: step_dem_wall_ and
  // step_dem_work_ keep it.
  trial_ok_ = false;
  exact_ok_ = false;
  ran_dem_this_step_ = false;
}

fem::SymmetricTensor<2, 3> DemMaterialPoint::stress() const
{
  return to_symmetric_tensor(last_response().stress);
}

namespace
{
void pack_response(std::vector<char> &buffer, const dem::HomogenizedResponse &r)
{
  fem::pack_value(buffer, r.stress);
  fem::pack_value(buffer, r.tangent);
  fem::pack_value(buffer, r.fallback);
  fem::pack_value(buffer, r.steps);
  fem::pack_value(buffer, r.relax_steps);
  fem::pack_value(buffer, r.relaxed);
}

void unpack_response(const std::vector<char> &buffer, std::size_t &position, dem::HomogenizedResponse &r)
{
  fem::unpack_value(buffer, position, r.stress);
  fem::unpack_value(buffer, position, r.tangent);
  fem::unpack_value(buffer, position, r.fallback);
  fem::unpack_value(buffer, position, r.steps);
  fem::unpack_value(buffer, position, r.relax_steps);
  fem::unpack_value(buffer, position, r.relaxed);
}
} // namespace

void DemMaterialPoint::pack(std::vector<char> &buffer) const
{
  // Binary, not the cell's text format: a repartition packs every cell of a rank (~0.06 ms
  // each, against ~4 ms through the text for 400 grains: benchmarks/run.sh cell_image).
  committed_.pack(buffer);
  fem::pack_value(buffer, committed_alpha_); // the secant ratio steers the next tangent
  // The measured cost travels with the cell (load balancing after a migration or a restart)
  // and the counters keep the output fields continuous.
  // The committed answer itself (stress, tangent as returned, i.e. scaled or fallback): the
  // first assembly of the next step reuses it, so a restored point must hold the same bits.
  pack_response(buffer, committed_response_);
  // Step skipping: the cell's own answer (base of the skipped answers) and what was skipped.
  pack_response(buffer, cell_response_);
  fem::pack_value(buffer, pending_);
  fem::pack_value(buffer, skipped_in_a_row_);
  fem::pack_value(buffer, indicator_);
  fem::pack_value(buffer, indicator_rate_);
  fem::pack_value(buffer, n_skipped_steps_);
  fem::pack_value(buffer, committed_wall_);
  fem::pack_value(buffer, committed_cost_);
  fem::pack_value(buffer, committed_work_);
  fem::pack_value(buffer, n_dem_runs_);
  fem::pack_value(buffer, n_reused_);
  fem::pack_value(buffer, n_tangent_answers_);
}

void DemMaterialPoint::unpack(const std::vector<char> &buffer, std::size_t &position)
{
  committed_.unpack(buffer, position);
  fem::unpack_value(buffer, position, committed_alpha_);
  unpack_response(buffer, position, committed_response_);
  unpack_response(buffer, position, cell_response_);
  fem::unpack_value(buffer, position, pending_);
  fem::unpack_value(buffer, position, skipped_in_a_row_);
  fem::unpack_value(buffer, position, indicator_);
  fem::unpack_value(buffer, position, indicator_rate_);
  fem::unpack_value(buffer, position, n_skipped_steps_);
  fem::unpack_value(buffer, position, committed_wall_);
  fem::unpack_value(buffer, position, committed_cost_);
  fem::unpack_value(buffer, position, committed_work_);
  fem::unpack_value(buffer, position, n_dem_runs_);
  fem::unpack_value(buffer, position, n_reused_);
  fem::unpack_value(buffer, position, n_tangent_answers_);
  step_dem_wall_ = 0.0;
  step_dem_work_ = 0.0;
  exact_ok_      = false;
  trial_ok_ = false;
}

double DemMaterialPoint::cost() const
{
  return settings_->balance_by_wall_time ? committed_cost_ : committed_work_;
}

std::vector<std::string> DemMaterialPoint::field_names() const
{
  return {"solid_fraction [-]", "coordination [-]", "liquid_bonds_per_grain [-]", "n_bridges [-]",
          "capillary_share_of_p [-]", "fabric_anisotropy [-]", "dem_steps [-]", "relax_steps [-]", "update_wall_time [s]",
          "fallback_tangent [-]", "dem_runs [-]", "reused_answers [-]", "tangent_answers [-]",
          "step_dem_wall_time [s]", "water_content [-]", "skipped_steps [-]", "tangent_error_indicator [-]",
          "grains [-]", "mobilised_strength [-]", "ran_dem [-]"};
}

std::vector<double> DemMaterialPoint::fields_of(const dem::PeriodicCell &c, const dem::HomogenizedResponse &r,
                                                double wall, bool ran_dem) const
{
  // -1: no surrogate, so no yield surface to measure against (as the indicator before a DEM answer).
  double mobilised = settings_->surrogate_yield_ratio > 0.0 ? mobilisation(r.stress) : -1.0;
  if (!std::isfinite(mobilised))
    mobilised = 1e30; // beyond the apex: a finite flag VTU readers can colour
  const double n = static_cast<double>(c.grains.size());
  const double p = dem::mean_pressure(c.stress());
  return {c.solid_fraction(), 2.0 * c.n_contacts() / n, 2.0 * c.n_bridges() / n, double(c.n_bridges()),
          std::abs(p) > 0 ? dem::mean_pressure(c.stress_capillary()) / p : 0.0, dem::fabric_anisotropy(c),
          double(r.steps), double(r.relax_steps), wall, r.fallback ? 1.0 : 0.0, n_dem_runs_, n_reused_, n_tangent_answers_,
          committed_cost_, c.water.content, n_skipped_steps_,
          std::isfinite(indicator_) ? indicator_ : -1.0, n, mobilised, ran_dem ? 1.0 : 0.0};
}

std::vector<double> DemMaterialPoint::field_values() const
{
  // A skipped trial has no cell of its own: the committed cell describes its structure.
  if (trial_ok_ && !trial_is_committed_ && !trial_skipped_)
    return fields_of(trial_, trial_response_, trial_wall_, true);
  // The committed answer is a DEM answer unless it closed a skipped step.
  return fields_of(committed_, committed_response_, committed_wall_, skipped_in_a_row_ == 0);
}

std::unique_ptr<fem::MaterialPoint> DemMaterialPoint::clone() const
{
  return std::make_unique<DemMaterialPoint>(*this);
}

bool DemMaterialPoint::write_snapshot(const std::string &prefix, const std::string &suffix,
                                      const std::array<double, 3> &position) const
{
  const dem::PeriodicCell &cell = committed_cell();
  dem::Vec3 centroid = dem::Vec3::Zero();
  for (const auto &x : cell.grains.x)
    centroid += x;
  if (!cell.grains.x.empty())
    centroid /= static_cast<double>(cell.grains.x.size());
  const dem::Vec3 offset = dem::Vec3(position[0], position[1], position[2]) - centroid;
  dem::write_grains_vtu(cell, prefix + "grains" + suffix, offset);
  dem::write_network_vtu(cell, prefix + "network" + suffix, offset);
  return true;
}
} // namespace meniscus::coupling
