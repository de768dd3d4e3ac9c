// Implementation of QuasiStaticProblem; included only by the explicit-instantiation units
// quasi_static_problem_2d.cc and quasi_static_problem_3d.cc.
#pragma once

#include <deal.II/base/function.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>
#include <deal.II/distributed/solution_transfer.h>

#include <boost/serialization/map.hpp>
#include <boost/serialization/string.hpp>

#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q1.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/solver_gmres.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_solver.h>
#include <deal.II/lac/trilinos_sparsity_pattern.h>
#include <deal.II/numerics/vector_tools.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <sstream>
#include <thread>

#include "fem/anderson.h"
#include "fem/atomic_file.h"
#include "fem/concurrent_jobs.h"
#include "fem/quasi_static_problem.h"

namespace meniscus::fem
{
namespace internal
{
/// One component of a prescribed displacement as a deal.II Function, for boundary interpolation.
template <int dim>
class ComponentValue : public dealii::Function<dim>
{
public:
  ComponentValue(const DisplacementCondition<dim> &c, double t)
    : dealii::Function<dim>(dim)
    , condition_(c)
    , t_(t)
  {}
  double value(const Point<dim> &p, const unsigned int component) const override
  {
    return component == condition_.component ? condition_.value(p, t_) : 0.0;
  }

private:
  const DisplacementCondition<dim> &condition_;
  double                            t_;
};

} // namespace internal

template <int dim>
QuasiStaticProblem<dim>::QuasiStaticProblem(const MPI_Comm communicator, BoundaryValueProblem<dim> problem,
                                            FiniteElementSettings element, NewtonSettings newton,
                                            LoadStepping stepping, LinearSolverSettings solver,
                                            OutputSettings output)
  : communicator_(communicator)
  , problem_(std::move(problem))
  , newton_(newton)
  , stepping_(stepping)
  , solver_(solver)
  , output_(output)
  , pcout_(std::cout, output.verbose && dealii::Utilities::MPI::this_mpi_process(communicator) == 0)
  , timer_(communicator, pcout_, dealii::TimerOutput::never, dealii::TimerOutput::wall_times)
  , triangulation_(communicator)
  , fe_(dealii::FE_Q<dim>(element.degree), dim)
  , dof_handler_(triangulation_)
  , quadrature_(element.quadrature_points)
  , face_quadrature_(element.degree + 1)
{}

template <int dim>
QuasiStaticProblem<dim>::~QuasiStaticProblem()
{
  // Material points before the triangulation they are attached to.
  qp_data_.clear();
  dof_handler_.clear();
}

template <int dim>
dealii::types::global_dof_index QuasiStaticProblem<dim>::n_dofs() const
{
  return dof_handler_.n_dofs();
}

template <int dim>
void QuasiStaticProblem<dim>::setup()
{
  {
    dealii::TimerOutput::Scope scope(timer_, "setup");
    problem_.make_mesh(triangulation_);
    distribute();
  }
  // Outside the timer scope: a material factory that refuses its input (std::invalid_argument
  // or the caller's own error type) must reach the caller without the timer's notes about an
  // uncaught exception.
  create_materials();
  pcout_ << problem_.name << ": " << triangulation_.n_global_active_cells() << " cells, "
         << dof_handler_.n_dofs() << " dofs, Q" << fe_.degree << ", "
         << dealii::Utilities::MPI::n_mpi_processes(communicator_) << " rank(s)\n";
  is_setup_ = true;
}

template <int dim>
void QuasiStaticProblem<dim>::distribute()
{
  dof_handler_.distribute_dofs(fe_);
  owned_dofs_ = dof_handler_.locally_owned_dofs();
  relevant_dofs_.clear();
  dealii::DoFTools::extract_locally_relevant_dofs(dof_handler_, relevant_dofs_);

  boundary_dofs_.clear();
  for (const auto b : triangulation_.get_boundary_ids())
    for (unsigned int c = 0; c < dim; ++c)
      {
        dealii::ComponentMask mask(dim, false);
        mask.set(c, true);
        boundary_dofs_[{b, c}] = dealii::DoFTools::extract_boundary_dofs(dof_handler_, mask, {b});
      }

  for (auto *v : {&rhs_, &unconstrained_residual_, &internal_force_, &solution_owned_, &committed_owned_, &last_increment_})
    v->reinit(owned_dofs_, communicator_);
  last_dt_ = 0.0; // a previous increment is numbered by the dofs it was computed on
  solution_.reinit(owned_dofs_, relevant_dofs_, communicator_);
  increment_.reinit(owned_dofs_, relevant_dofs_, communicator_);

  support_points_.clear();
  if (std::any_of(problem_.displacements.begin(), problem_.displacements.end(),
                  [](const auto &c) { return bool(c.where); }))
    {
      dealii::DoFTools::map_dofs_to_support_points(dealii::MappingQ1<dim>(), dof_handler_, support_points_);
      for (const auto &c : problem_.displacements)
        if (c.where)
          {
            dealii::ComponentMask mask(dim, false);
            mask.set(c.component, true);
            unsigned int selected = 0;
            for (const auto dof : dealii::DoFTools::extract_boundary_dofs(dof_handler_, mask, {c.boundary}))
              if (c.where(support_points_.at(dof)))
                ++selected;
            if (dealii::Utilities::MPI::sum(selected, communicator_) == 0)
              throw std::invalid_argument("a point or line support selects no node of boundary " +
                                          std::to_string(c.boundary) + " (the mesh has no node there)");
          }
    }
  make_constraints(0.0, true);
  dealii::TrilinosWrappers::SparsityPattern sparsity(owned_dofs_, owned_dofs_, relevant_dofs_, communicator_);
  dealii::DoFTools::make_sparsity_pattern(dof_handler_, sparsity, constraints_, false,
                                          dealii::Utilities::MPI::this_mpi_process(communicator_));
  sparsity.compress();
  matrix_.clear();
  matrix_.reinit(sparsity);
}

template <int dim>
void QuasiStaticProblem<dim>::create_materials()
{
  qp_data_.clear();
  dealii::FEValues<dim> fe_values(fe_, quadrature_, dealii::update_quadrature_points);
  for (const auto &cell : dof_handler_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        qp_data_.initialize(cell, quadrature_.size());
        fe_values.reinit(cell);
        auto data = qp_data_.get_data(cell);
        for (unsigned int q = 0; q < quadrature_.size(); ++q)
          data[q]->material = problem_.material(fe_values.quadrature_point(q));
      }
}

template <int dim>
double QuasiStaticProblem<dim>::cell_cost(const typename dealii::Triangulation<dim>::cell_iterator &cell) const
{
  double c = 0;
  for (const auto &d : qp_data_.get_data(cell))
    c += d->material->cost();
  return c;
}

template <int dim>
double QuasiStaticProblem<dim>::imbalance() const
{
  double mine = 0;
  for (const auto &cell : triangulation_.active_cell_iterators())
    if (cell->is_locally_owned())
      mine += cell_cost(cell);
  const double max  = dealii::Utilities::MPI::max(mine, communicator_);
  const double mean = dealii::Utilities::MPI::sum(mine, communicator_) /
                      dealii::Utilities::MPI::n_mpi_processes(communicator_);
  return mean > 0 ? max / mean : 1.0;
}

template <int dim>
std::map<std::string, unsigned int> QuasiStaticProblem<dim>::cost_weights() const
{
  // Weights proportional to the measured cost, scaled so that the mean cell weighs 1e5 (ample
  // resolution, far from the 32-bit limit for any cost ratio up to 4e4), and at least 1: a cell
  // that cost nothing (closed-form law, first step) still counts, so a partition never puts
  // all the cheap cells on one rank for free.
  double sum = 0;
  std::vector<std::pair<std::string, double>> costs;
  for (const auto &cell : triangulation_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        costs.emplace_back(cell->id().to_string(), cell_cost(cell));
        sum += costs.back().second;
      }
  sum = dealii::Utilities::MPI::sum(sum, communicator_);
  const double mean = sum / triangulation_.n_global_active_cells();
  std::map<std::string, unsigned int> w;
  for (const auto &[id, c] : costs)
    w[id] = mean > 0 ? static_cast<unsigned int>(std::clamp(std::llround(1e5 * c / mean), 1LL, 4000000000LL)) : 100000u;
  return w;
}

template <int dim>
void QuasiStaticProblem<dim>::repartition(const std::map<std::string, unsigned int> &weights)
{
  dealii::TimerOutput::Scope scope(timer_, "repartition and migration");
  using cell_iterator = typename dealii::Triangulation<dim>::cell_iterator;
  using CellStatus    = typename dealii::Triangulation<dim>::CellStatus;
  using VectorType    = dealii::TrilinosWrappers::MPI::Vector;
  // The committed displacement and the activation offsets (as a value and a presence field,
  // since they are keyed by dof numbers that the new partition renumbers) move with the mesh.
  VectorType offsets_owned(owned_dofs_, communicator_), present_owned(owned_dofs_, communicator_);
  for (const auto &[dof, v] : activation_offsets_)
    if (owned_dofs_.is_element(dof))
      {
        offsets_owned(dof) = v;
        present_owned(dof) = 1;
      }
  offsets_owned.compress(dealii::VectorOperation::insert);
  present_owned.compress(dealii::VectorOperation::insert);
  VectorType committed(owned_dofs_, relevant_dofs_, communicator_), offsets(committed), present(committed);
  committed = committed_owned_;
  offsets   = offsets_owned;
  present   = present_owned;
  dealii::parallel::distributed::SolutionTransfer<dim, VectorType> transfer(dof_handler_);
  transfer.prepare_for_coarsening_and_refinement(std::vector<const VectorType *>{&committed, &offsets, &present});

  // Every material point's committed state travels with its mesh cell (pack/unpack).
  const unsigned int handle = triangulation_.register_data_attach(
    [this](const cell_iterator &cell, const CellStatus status) {
      std::vector<char> b;
      if (status == dealii::Triangulation<dim>::CELL_PERSIST && cell->is_active())
        pack_cell_state(cell, b);
      return b;
    },
    /*returns_variable_size_data=*/true);

  auto connection = triangulation_.signals.weight.connect(
    [&weights](const cell_iterator &cell, const CellStatus) -> unsigned int {
      const auto it = weights.find(cell->id().to_string());
      return it == weights.end() ? 1u : it->second;
    });
  // Ranks know the weights of their own cells only, which is all p4est asks of them.
  triangulation_.repartition();
  connection.disconnect();

  distribute();
  create_materials();
  triangulation_.notify_ready_to_unpack(
    handle, [this](const cell_iterator &cell, const CellStatus,
                   const boost::iterator_range<std::vector<char>::const_iterator> &data) {
      const std::vector<char> b(data.begin(), data.end());
      std::size_t             pos = 0;
      unpack_cell_state(cell, b, pos);
      if (pos != b.size())
        throw std::runtime_error("migrated cell state has the wrong size");
    });
  VectorType c(owned_dofs_, communicator_), o(owned_dofs_, communicator_), m(owned_dofs_, communicator_);
  std::vector<VectorType *> out{&c, &o, &m};
  transfer.interpolate(out);
  committed_owned_ = c;
  solution_owned_  = c;
  solution_        = solution_owned_;
  VectorType o_ghost(owned_dofs_, relevant_dofs_, communicator_), m_ghost(o_ghost);
  o_ghost = o;
  m_ghost = m;
  activation_offsets_.clear();
  for (const auto dof : relevant_dofs_)
    if (m_ghost(dof) > 0.5)
      activation_offsets_[dof] = o_ghost(dof);
  partition_weights_ = weights;
}

template <int dim>
bool QuasiStaticProblem<dim>::balance_load(double threshold)
{
  if (dealii::Utilities::MPI::n_mpi_processes(communicator_) == 1)
    return false;
  const double before = imbalance();
  if (!(before > threshold))
    return false;
  // Every rank holds the weights of all cells, so that any earlier partition can be recreated.
  std::map<std::string, unsigned int> weights;
  for (const auto &part : dealii::Utilities::MPI::all_gather(communicator_, cost_weights()))
    weights.insert(part.begin(), part.end());
  const auto previous = partition_weights_;
  const std::vector<unsigned int> counts_before =
    dealii::Utilities::MPI::all_gather(communicator_, triangulation_.n_locally_owned_active_cells());
  repartition(weights);
  double after = imbalance(); // the costs moved with their cells
  bool   reverted = false;
  if (after > before)
    {
      // p4est gives each rank the cells whose weight starts in its share of the total, so with
      // few, heavy cells a cut can overshoot; then the earlier partition (a deterministic
      // function of its weights, none: equal cell counts) is better and is put back.
      repartition(previous);
      after    = imbalance();
      reverted = true;
    }
  const std::vector<unsigned int> counts_after =
    dealii::Utilities::MPI::all_gather(communicator_, triangulation_.n_locally_owned_active_cells());
  std::ostringstream os;
  for (unsigned int r = 0; r < counts_after.size(); ++r)
    os << (r ? "/" : "") << counts_before[r] << "->" << counts_after[r];
  pcout_ << "  load balance: imbalance of the measured cell costs " << before << " -> " << after
         << " (cells per rank " << os.str() << (reverted ? "; the cost-weighted cut overshot, previous partition kept" : "")
         << ")\n";
  balance_log_.push_back({time_, before, after});
  return !reverted;
}

template <int dim>
void QuasiStaticProblem<dim>::make_constraints(double t, bool homogeneous)
{
  constraints_.clear();
  constraints_.reinit(relevant_dofs_);
  dealii::DoFTools::make_hanging_node_constraints(dof_handler_, constraints_);
  // Later conditions win on shared dofs (corners), so the order of the list is the priority.
  std::map<dealii::types::global_dof_index, double> values;
  const double s = load_time(t);
  for (const auto &c : problem_.displacements)
    {
      if (!(s > c.active_after))
        continue;
      dealii::ComponentMask mask(dim, false);
      mask.set(c.component, true);
      std::map<dealii::types::global_dof_index, double> these;
      dealii::VectorTools::interpolate_boundary_values(dof_handler_, c.boundary,
                                                       internal::ComponentValue<dim>(c, s), these, mask);
      const bool relative = std::isfinite(c.active_after);
      for (const auto &[dof, v] : these)
        {
          if (c.where && !c.where(support_points_.at(dof)))
            continue;
          double offset = 0;
          if (relative)
            {
              // The committed displacement at activation (solution_ equals the committed state
              // whenever the inhomogeneous constraints are built, at the start of a step).
              auto it = activation_offsets_.find(dof);
              if (it == activation_offsets_.end())
                it = activation_offsets_.emplace(dof, solution_(dof)).first;
              offset = it->second;
            }
          values[dof] = v + offset;
        }
    }
  for (const auto &[dof, v] : values)
    if (!constraints_.is_constrained(dof))
      {
        constraints_.add_line(dof);
        if (!homogeneous)
          constraints_.set_inhomogeneity(dof, v - solution_(dof));
      }
  constraints_.close();
}

template <int dim>
void QuasiStaticProblem<dim>::wait_for_all_ranks() const
{
  // Not MPI_Barrier: Open MPI's blocking calls poll, and a rank that waits would keep its core
  // busy. Asleep between tests, it leaves its core to the threads of a rank still at work
  // (ranks x material threads > cores, unbound), at the price of up to 0.1 ms per assembly.
  MPI_Request request;
  MPI_Ibarrier(communicator_, &request);
  for (int done = 0;;)
    {
      MPI_Test(&request, &done, MPI_STATUS_IGNORE);
      if (done)
        return;
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
}

template <int dim>
double QuasiStaticProblem<dim>::assemble(double t, bool with_matrix)
{
  dealii::TimerOutput::Scope scope(timer_, with_matrix ? "assembly: tangent and residual" : "assembly: residual only");
  if (with_matrix)
    matrix_ = 0;
  rhs_                    = 0;
  unconstrained_residual_ = 0;
  internal_force_         = 0;
  set_increment(solution_owned_);

  const double          s   = load_time(t); // loads at load time s, materials at pseudo-time t
  const unsigned int    n_q = quadrature_.size(), n_dofs_cell = fe_.n_dofs_per_cell();
  dealii::FEValues<dim> fe_values(fe_, quadrature_,
                                  dealii::update_values | dealii::update_gradients |
                                    dealii::update_quadrature_points | dealii::update_JxW_values);
  dealii::FEFaceValues<dim> fe_face(fe_, face_quadrature_,
                                    dealii::update_values | dealii::update_quadrature_points |
                                      dealii::update_normal_vectors | dealii::update_JxW_values);
  const dealii::FEValuesExtractors::Vector displacement(0);
  dealii::FullMatrix<double> cell_matrix(n_dofs_cell, n_dofs_cell);
  dealii::Vector<double>     cell_rhs(n_dofs_cell), cell_internal(n_dofs_cell), cell_residual(n_dofs_cell);
  std::vector<dealii::types::global_dof_index> dofs(n_dofs_cell);
  std::vector<Tensor<2, dim>>                  grads(n_q);
  std::vector<unsigned int>                    comp(n_dofs_cell);
  for (unsigned int a = 0; a < n_dofs_cell; ++a)
    comp[a] = fe_.system_to_component_index(a).first;
  std::vector<Tensor<1, dim>> shape_grad(n_dofs_cell);
  double C[dim][dim][dim][dim];

  // The material updates first, all of this rank's points (on material_threads_ threads), then
  // the assembly from their answers in cell order: the sums, hence the result, do not depend
  // on the number of threads. A point whose update fails (TrialStateError) fails the whole
  // iterate, but the other points are still evaluated: which ones a stop would leave out
  // depends on the threads' timing, and their work counts in the points' costs (load
  // balancing), which must not. Every rank takes part in the collective calls either way.
  struct PointUpdate
  {
    MaterialPoint   *material;
    Tensor<2, 3>     H; // plane strain: the dim x dim gradient embedded in 3x3, out-of-plane zero
    MaterialResponse response;
    bool             failed = false;
    std::string      failure;
  };
  std::vector<PointUpdate> updates;
  std::vector<typename dealii::DoFHandler<dim>::active_cell_iterator> owned_cells;
  for (const auto &cell : dof_handler_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        owned_cells.push_back(cell);
        fe_values.reinit(cell);
        fe_values[displacement].get_function_gradients(increment_, grads);
        const auto data = qp_data_.get_data(cell);
        for (unsigned int q = 0; q < n_q; ++q)
          {
            PointUpdate u{data[q]->material.get(), {}, {}, false, {}};
            for (unsigned int i = 0; i < dim; ++i)
              for (unsigned int j = 0; j < dim; ++j)
                u.H[i][j] = grads[q][i][j];
            u.material->set_time(t); // serially: a material may evaluate shared functions of t
            updates.push_back(std::move(u));
          }
      }
  std::vector<std::size_t> order(updates.size());
  for (std::size_t k = 0; k < order.size(); ++k)
    order[k] = k;
  if (material_threads_ > 1)
    // Longest first, by the cost of each point's last step (MaterialPoint::cost()).
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return updates[a].material->cost() > updates[b].material->cost();
    });
  const auto jobs = run_concurrently(order, material_threads_, [&](std::size_t k) {
    try
      {
        updates[k].response = updates[k].material->update(updates[k].H);
      }
    catch (const TrialStateError &e)
      {
        updates[k].failed  = true;
        updates[k].failure = e.what();
      }
    return true;
  });
  parallel_times_.idle_threads += jobs.idle_thread_seconds;
  std::string failure;
  for (std::size_t k = 0; k < updates.size() && failure.empty(); ++k)
    if (updates[k].failed)
      {
        const auto        cell = owned_cells[k / n_q];
        const unsigned    q    = k % n_q;
        std::ostringstream where;
        fe_values.reinit(cell);
        where << "at the Gauss point (" << fe_values.quadrature_point(q) << ") of rank "
              << dealii::Utilities::MPI::this_mpi_process(communicator_) << ": " << updates[k].failure;
        failure = where.str();
      }

  for (std::size_t c = 0; c < owned_cells.size() && failure.empty(); ++c)
    {
      const auto &cell = owned_cells[c];
      fe_values.reinit(cell);
      cell_matrix   = 0;
      cell_rhs      = 0;
      cell_internal = 0;
      auto data = qp_data_.get_data(cell);
      for (unsigned int q = 0; q < n_q; ++q)
        {
          const PointUpdate &u = updates[c * n_q + q];
          const MaterialResponse &r = u.response;
          data[q]->trial_strain    = data[q]->committed_strain + dealii::symmetrize(u.H);
          const double JxW         = fe_values.JxW(q);
          for (unsigned int i = 0; i < dim; ++i)
            for (unsigned int j = 0; j < dim; ++j)
              for (unsigned int k = 0; k < dim; ++k)
                for (unsigned int l = 0; l < dim; ++l)
                  C[i][j][k][l] = r.tangent[i][j][k][l] * JxW;
          Tensor<1, dim> body;
          if (problem_.body_force)
            body = problem_.body_force(fe_values.quadrature_point(q), s);
          for (unsigned int a = 0; a < n_dofs_cell; ++a)
            shape_grad[a] = fe_values.shape_grad(a, q);
          for (unsigned int a = 0; a < n_dofs_cell; ++a)
            {
              const unsigned int i  = comp[a];
              const auto        &ga = shape_grad[a];
              double             f  = 0;
              for (unsigned int j = 0; j < dim; ++j)
                f += r.stress[i][j] * ga[j];
              cell_internal(a) += f * JxW;
              cell_rhs(a) += body[i] * fe_values.shape_value(a, q) * JxW;
              if (!with_matrix)
                continue;
              double Cg[dim][dim]; // Cg[k][l] = ga_j C_ijkl
              for (unsigned int k = 0; k < dim; ++k)
                for (unsigned int l = 0; l < dim; ++l)
                  {
                    double s = 0;
                    for (unsigned int j = 0; j < dim; ++j)
                      s += ga[j] * C[i][j][k][l];
                    Cg[k][l] = s;
                  }
              for (unsigned int b = 0; b < n_dofs_cell; ++b)
                {
                  const unsigned int k  = comp[b];
                  const auto        &gb = shape_grad[b];
                  double             s  = 0;
                  for (unsigned int l = 0; l < dim; ++l)
                    s += Cg[k][l] * gb[l];
                  cell_matrix(a, b) += s;
                }
            }
        }
      if (!problem_.tractions.empty() && cell->at_boundary())
        for (const auto f : cell->face_indices())
          if (cell->face(f)->at_boundary())
            for (const auto &tc : problem_.tractions)
              if (tc.boundary == cell->face(f)->boundary_id())
                {
                  fe_face.reinit(cell, f);
                  for (unsigned int q = 0; q < face_quadrature_.size(); ++q)
                    {
                      const auto tr = tc.traction(fe_face.quadrature_point(q), fe_face.normal_vector(q), s);
                      for (unsigned int a = 0; a < n_dofs_cell; ++a)
                        cell_rhs(a) += tr[comp[a]] * fe_face.shape_value(a, q) * fe_face.JxW(q);
                    }
                }
      cell_rhs -= cell_internal;
      for (unsigned int a = 0; a < n_dofs_cell; ++a)
        cell_residual(a) = -cell_rhs(a);
      cell->get_dof_indices(dofs);
      if (with_matrix)
        constraints_.distribute_local_to_global(cell_matrix, cell_rhs, dofs, matrix_, rhs_);
      else
        constraints_.distribute_local_to_global(cell_rhs, dofs, rhs_);
      unconstrained_residual_.add(dofs, cell_residual);
      internal_force_.add(dofs, cell_internal);
    }
  // The time this rank waits for the slowest one (whose material updates took longer: more work
  // or a slower core) is measured apart from the communication itself, which the barrier leaves
  // on its own. Not with timer_: its wall-time sections are synchronised by barriers, and
  // report the slowest rank.
  const auto t_local = std::chrono::steady_clock::now();
  wait_for_all_ranks();
  const auto t_synchronised = std::chrono::steady_clock::now();
  parallel_times_.waiting += std::chrono::duration<double>(t_synchronised - t_local).count();
  struct Communication
  {
    std::chrono::steady_clock::time_point start;
    double                               &total;
    ~Communication() { total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
  } communication{t_synchronised, parallel_times_.communication};
  if (with_matrix)
    matrix_.compress(dealii::VectorOperation::add);
  rhs_.compress(dealii::VectorOperation::add);
  unconstrained_residual_.compress(dealii::VectorOperation::add);
  internal_force_.compress(dealii::VectorOperation::add);
  // One reduction per assembly; the messages are gathered only when some rank failed.
  if (dealii::Utilities::MPI::max(failure.empty() ? 0u : 1u, communicator_) > 0)
    for (const auto &message : dealii::Utilities::MPI::all_gather(communicator_, failure))
      if (!message.empty())
        throw TrialStateError(message); // on every rank: the first failure of the lowest rank
  force_scale_ = internal_force_.l2_norm();
  return rhs_.l2_norm();
}

template <int dim>
double QuasiStaticProblem<dim>::out_of_balance(double t)
{
  if (!is_setup_)
    setup();
  const double r = assemble(t, false);
  return r == 0.0 ? 0.0 : r / force_scale_;
}

template <int dim>
void QuasiStaticProblem<dim>::solve_linear(dealii::TrilinosWrappers::MPI::Vector &du)
{
  dealii::TimerOutput::Scope scope(timer_, "linear solve");
  du = 0;
  dealii::SolverControl control(solver_.max_iterations,
                                std::max(1e-300, solver_.relative_tolerance * rhs_.l2_norm()));
  if (solver_.type == LinearSolverSettings::Type::direct)
    {
      dealii::TrilinosWrappers::SolverDirect::AdditionalData data(false, "Amesos_Klu");
      dealii::TrilinosWrappers::SolverDirect                 direct(control, data);
      direct.solve(matrix_, du, rhs_);
      return;
    }
  dealii::TrilinosWrappers::PreconditionAMG                 amg;
  dealii::TrilinosWrappers::PreconditionAMG::AdditionalData data;
  data.elliptic              = true;
  data.higher_order_elements = fe_.degree > 1;
  data.smoother_sweeps       = 2;
  data.aggregation_threshold = 0.02;
  dealii::DoFTools::extract_constant_modes(dof_handler_, dealii::ComponentMask(dim, true), data.constant_modes);
  amg.initialize(matrix_, data);
  if (solver_.type == LinearSolverSettings::Type::cg_amg)
    {
      dealii::SolverCG<dealii::TrilinosWrappers::MPI::Vector> cg(control);
      cg.solve(matrix_, du, rhs_, amg);
    }
  else
    {
      dealii::SolverGMRES<dealii::TrilinosWrappers::MPI::Vector> gmres(
        control, typename dealii::SolverGMRES<dealii::TrilinosWrappers::MPI::Vector>::AdditionalData(100));
      gmres.solve(matrix_, du, rhs_, amg);
    }
}

template <int dim>
void QuasiStaticProblem<dim>::set_increment(const dealii::TrilinosWrappers::MPI::Vector &u)
{
  dealii::TrilinosWrappers::MPI::Vector d(u);
  d -= committed_owned_;
  increment_ = d;
}

template <int dim>
double QuasiStaticProblem<dim>::largest_gradient_increment(const dealii::TrilinosWrappers::MPI::Vector &u)
{
  set_increment(u); // assemble() sets it again from the solution it assembles
  dealii::FEValues<dim> fe_values(fe_, quadrature_, dealii::update_gradients);
  const dealii::FEValuesExtractors::Vector displacement(0);
  std::vector<Tensor<2, dim>> grads(quadrature_.size());
  double largest = 0.0;
  for (const auto &cell : dof_handler_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        fe_values.reinit(cell);
        fe_values[displacement].get_function_gradients(increment_, grads);
        for (const auto &g : grads)
          for (unsigned int i = 0; i < dim; ++i)
            for (unsigned int j = 0; j < dim; ++j)
              largest = std::max(largest, std::abs(g[i][j]));
      }
  return dealii::Utilities::MPI::max(largest, communicator_);
}

template <int dim>
bool QuasiStaticProblem<dim>::solve_step(double t_new)
{
  if (!is_setup_)
    setup();
  current_residuals_.clear();
  last_trial_failure_.clear();
  set_exact(false); // approximate answers are allowed again (a failed re-check ends them for its step)
  const bool full_newton = newton_.tangent == NewtonSettings::Tangent::consistent;
  dealii::TrilinosWrappers::MPI::Vector du(owned_dofs_, communicator_), previous(solution_owned_);
  double r_prev = std::numeric_limits<double>::infinity(), r_first = 0;
  // The last residual of exact material answers only (MaterialPoint::approximate) in this step.
  double r_prev_exact = std::numeric_limits<double>::infinity();
  AndersonMixer<dealii::TrilinosWrappers::MPI::Vector> mixer(newton_.acceleration_memory);
  bool after_corner = false;
  for (const double b : problem_.breakpoints)
    after_corner = after_corner || std::abs(time_ - b) <= 1e-9 * std::max(1.0, std::abs(b));
  if (stepping_.extrapolate && last_dt_ > 0.0)
    {
      // A stage corner strictly between the start of the previous step and the end of this
      // one, in load time: the two steps follow different load paths.
      const double s0 = load_time(time_ - last_dt_), s2 = load_time(t_new);
      for (const double c : problem_.stage_corners)
        after_corner = after_corner || (c > std::min(s0, s2) + 1e-12 && c < std::max(s0, s2) - 1e-12);
    }
  const bool extrapolate = stepping_.extrapolate && last_dt_ > 0.0 && !after_corner;
  try
    {
      make_constraints(t_new, false);
      unsigned int first = 0;
      if (extrapolate)
        {
          // The predictor replaces iteration 0: the previous increment, scaled, with the
          // prescribed increments of this step at the constrained dofs.
          du = last_increment_;
          du *= (t_new - time_) / last_dt_;
          constraints_.distribute(du);
          solution_owned_ += du;
          solution_ = solution_owned_;
          first     = 1;
        }
      for (unsigned int it = first;; ++it)
        {
          if (it == 1)
            make_constraints(t_new, true); // the prescribed values are in place from here on
          const bool with_matrix = it == first || full_newton;
          double     r           = assemble(t_new, with_matrix);
          bool       approximate = false; // whether r (as finally assembled) holds approximate answers
          // Under the noise-floor bound a rise of ||r|| is noise: no backtracking there.
          const bool in_noise_band = r <= newton_.stagnation_tolerance * force_scale_;
          if (it >= 2 && newton_.line_search && r > (1 - 1e-4) * r_prev && !in_noise_band)
            {
              // Backtracking along the last Newton direction (Armijo on ||r||).
              double alpha = 1;
              for (unsigned int ls = 0; ls < newton_.max_line_search_steps && !(r <= (1 - 1e-4 * alpha) * r_prev); ++ls)
                {
                  alpha *= 0.5;
                  solution_owned_ = previous;
                  solution_owned_.add(alpha, du);
                  solution_ = solution_owned_;
                  r         = assemble(t_new, false);
                }
              if (with_matrix)
                r = assemble(t_new, true);
              mixer.reset(); // a rough stretch: extrapolating across it would mislead
            }
          if (it >= 1)
            {
              double tol = std::max(newton_.absolute_tolerance, newton_.relative_tolerance * force_scale_);
              // At the noise floor: ||r|| is under the stagnation bound
              // (NewtonSettings::stagnation_tolerance) and this iteration gained less than
              // stagnation_gain, or the step has spent its iteration budget.
              const auto stagnated = [&](double res, double before) {
                const bool budget_spent = newton_.accept_after_iterations > 0 && it >= newton_.accept_after_iterations;
                return res <= newton_.stagnation_tolerance * force_scale_ &&
                       (budget_spent || (it >= 2 && res > (1.0 - newton_.stagnation_gain) * before));
              };
              bool at_floor = stagnated(r, r_prev);
              approximate   = any_approximate();
              if ((r <= tol || at_floor) && approximate)
                {
                  // Converged on approximate material answers: confirm with exact updates only
                  // (points whose answer was exact reuse it), so that no approximation is ever
                  // committed. If the confirmation fails, Newton goes on from the exact state
                  // with exact answers only: the approximate and the exact material need not
                  // share an equilibrium, and alternating between them need not converge.
                  pcout_ << "    Newton " << std::setw(2) << it << "  |r| = " << std::scientific
                         << std::setprecision(3) << r << "  (approximate answers; exact re-check)"
                         << std::defaultfloat << '\n';
                  ++rechecks_;
                  set_exact(true);
                  r = assemble(t_new, with_matrix);
                  approximate = false;
                  tol = std::max(newton_.absolute_tolerance, newton_.relative_tolerance * force_scale_);
                  // At the noise floor only against an earlier exact residual of the step: that
                  // the exact answers miss more than the approximate ones is no sign of noise.
                  at_floor = stagnated(r, r_prev_exact);
                  if (!(r <= tol || at_floor))
                    ++failed_rechecks_;
                  else
                    set_exact(false);
                }
              current_residuals_.push_back(r);
              if (it == 1)
                r_first = r;
              pcout_ << "    Newton " << std::setw(2) << it << "  |r| = " << std::scientific
                     << std::setprecision(3) << r << "  (tol " << tol << ")" << std::defaultfloat << '\n';
              const bool accept_at_floor = !(r <= tol) && at_floor;
              if (accept_at_floor)
                {
                  ++stagnation_accepts_;
                  largest_accepted_residual_ = std::max(largest_accepted_residual_, r / force_scale_);
                  pcout_ << "    accepted at the noise floor (|r| / |f_int| = " << std::setprecision(3)
                         << r / force_scale_ << std::defaultfloat << ")\n";
                }
              if (r <= tol || accept_at_floor)
                {
                  if (stepping_.extrapolate)
                    {
                      last_increment_ = solution_owned_;
                      last_increment_ -= committed_owned_;
                      last_dt_ = t_new - time_;
                    }
                  commit_step();
                  time_ = t_new;
                  return true;
                }
              // A residual three orders above the first one means Newton left the basin of
              // attraction; cutting back is cheaper than iterating on.
              if (!std::isfinite(r) || r > 1e3 * std::max(r_first, tol) || it >= newton_.max_iterations)
                break;
            }
          solve_linear(du);
          constraints_.distribute(du);
          // From the second iterate on the prescribed values are in place (du is zero there),
          // so every iterate and update lives in the same space the mixer combines.
          if (it >= 1)
            mixer.accelerate(solution_owned_, du);
          if (newton_.max_iterate_strain > 0.0)
            {
              dealii::TrilinosWrappers::MPI::Vector trial(solution_owned_);
              trial += du;
              bool limited = false;
              for (int k = 0; k < 30 && largest_gradient_increment(trial) > newton_.max_iterate_strain; ++k)
                {
                  // Halves the free dofs only: distribute() puts the prescribed increments of
                  // the first iterate (inhomogeneous constraints) back whole.
                  du *= 0.5;
                  constraints_.distribute(du);
                  trial = solution_owned_;
                  trial += du;
                  limited = true;
                }
              if (limited)
                {
                  ++limited_iterates_;
                  mixer.reset(); // the scaled update is not the step the history predicts
                }
            }
          previous = solution_owned_;
          solution_owned_ += du;
          solution_ = solution_owned_;
          if (it >= 1)
            {
              r_prev = r;
              if (!approximate)
                r_prev_exact = r;
            }
        }
    }
  catch (const dealii::SolverControl::NoConvergence &e)
    {
      pcout_ << "    linear solver did not converge (" << e.last_step << " iterations)\n";
    }
  catch (const TrialStateError &e)
    {
      pcout_ << "    material update failed " << e.what() << '\n';
      ++trial_state_failures_;
      last_trial_failure_ = e.what();
    }
  catch (const dealii::ExceptionBase &e)
    {
      // A singular tangent (e.g. every point of a region at the apex) makes the direct solver
      // fail; on every rank alike, since the factorisation is collective. Treated as a failed step.
      pcout_ << "    linear solver failed: " << e.get_exc_name() << '\n';
    }
  rollback_step();
  return false;
}

template <int dim>
void QuasiStaticProblem<dim>::commit_step()
{
  for (const auto &cell : triangulation_.active_cell_iterators())
    if (cell->is_locally_owned())
      for (auto &d : qp_data_.get_data(cell))
        {
          d->material->commit();
          d->committed_strain = d->trial_strain;
        }
  committed_owned_ = solution_owned_;
  residual_history_.push_back(current_residuals_);
}

template <int dim>
bool QuasiStaticProblem<dim>::any_approximate() const
{
  unsigned int any = 0;
  for (const auto &cell : triangulation_.active_cell_iterators())
    if (cell->is_locally_owned())
      for (const auto &d : qp_data_.get_data(cell))
        if (d->material->approximate())
          any = 1;
  return dealii::Utilities::MPI::max(any, communicator_) > 0;
}

template <int dim>
void QuasiStaticProblem<dim>::set_exact(bool exact)
{
  for (const auto &cell : triangulation_.active_cell_iterators())
    if (cell->is_locally_owned())
      for (auto &d : qp_data_.get_data(cell))
        d->material->set_exact(exact);
}

template <int dim>
void QuasiStaticProblem<dim>::rollback_step()
{
  for (const auto &cell : triangulation_.active_cell_iterators())
    if (cell->is_locally_owned())
      for (auto &d : qp_data_.get_data(cell))
        {
          d->material->rollback();
          d->trial_strain = d->committed_strain;
        }
  solution_owned_ = committed_owned_;
  solution_       = solution_owned_;
}

template <int dim>
RunResult QuasiStaticProblem<dim>::run()
{
  if (!is_setup_)
    setup();
  RunResult    result;
  double       dt          = stepping_.initial_step;
  unsigned int last_output = static_cast<unsigned int>(-1);
  const double t_end       = problem_.end_time;
  if (steps_done_ == 0)
    write_snapshots(0);
  while (time_ < t_end * (1 - 1e-12))
    {
      double t_new = std::min(time_ + dt, t_end);
      // A step never jumps over a corner of the load program (a reversal would be skipped), and
      // one that ends within round-off of a corner ends on it: steps of 0.2 summed to
      // 1.9999999999999998 would otherwise evaluate the program a hair before its corner at 2.
      for (const double b : problem_.breakpoints)
        if (b > time_ + 1e-12 * std::max(1.0, std::abs(b)) && b < t_new + 1e-9 * std::max(1.0, std::abs(b)))
          {
            t_new = b;
            break;
          }
      pcout_ << "step " << result.steps + 1 << ": t = " << t_new << " (dt = " << t_new - time_ << ")\n";
      if (solve_step(t_new))
        {
          ++result.steps;
          ++steps_done_;
          const unsigned int its = residual_history_.back().size();
          result.newton_iterations += its;
          if (on_step)
            on_step(time_);
          write_snapshots(steps_done_);
          if (output_.interval > 0 && result.steps % output_.interval == 0 && !output_.directory.empty())
            {
              write_output(result.steps);
              last_output = result.steps;
            }
          if (its <= stepping_.easy_iterations)
            dt = std::min(dt * stepping_.growth_factor, stepping_.maximum_step);
          if (stop_requested && stop_requested() && time_ < t_end * (1 - 1e-12))
            {
              result.stop_reason = "stopped on request at t = " + std::to_string(time_);
              pcout_ << "  stop: " << result.stop_reason << '\n';
              break;
            }
        }
      else
        {
          ++result.cutbacks;
          // Cut back the step actually tried: one shortened to a corner of the load program
          // would otherwise be tried again unchanged.
          dt = std::min(dt, t_new - time_) * stepping_.cutback_factor;
          pcout_ << "  no convergence: cut back to dt = " << dt << '\n';
          if (dt < stepping_.minimum_step)
            {
              std::ostringstream os;
              os << "step fell below the minimum (" << stepping_.minimum_step << ") at t = " << time_;
              if (!last_trial_failure_.empty())
                os << "; its last try: material update failed " << last_trial_failure_;
              result.stop_reason = os.str();
              pcout_ << "  stop: " << result.stop_reason << '\n';
              if (checkpoint_hook)
                checkpoint_hook(time_);
              break;
            }
        }
    }
  result.exact_rechecks  = rechecks_;
  result.failed_rechecks = failed_rechecks_;
  result.steps_accepted_at_stagnation = stagnation_accepts_;
  result.largest_accepted_residual    = largest_accepted_residual_;
  result.failed_material_updates      = trial_state_failures_;
  result.limited_iterates             = limited_iterates_;
  result.completed  = time_ >= t_end * (1 - 1e-12);
  result.final_time = time_;
  if (result.completed)
    result.stop_reason = "reached the end of the load program";
  if (!output_.directory.empty() && last_output != result.steps)
    write_output(result.steps);
  return result;
}

template <int dim>
Tensor<1, dim> QuasiStaticProblem<dim>::reaction(boundary_id boundary) const
{
  Tensor<1, dim> f;
  for (unsigned int c = 0; c < dim; ++c)
    {
      const auto it = boundary_dofs_.find({boundary, c});
      if (it == boundary_dofs_.end())
        continue;
      for (const auto i : it->second)
        if (owned_dofs_.is_element(i))
          f[c] += unconstrained_residual_(i);
    }
  return dealii::Utilities::MPI::sum(f, communicator_);
}

template <int dim>
double QuasiStaticProblem<dim>::max_abs_displacement(boundary_id boundary, unsigned int component) const
{
  double     m  = 0;
  const auto it = boundary_dofs_.find({boundary, component});
  if (it != boundary_dofs_.end())
    for (const auto i : it->second)
      if (owned_dofs_.is_element(i))
        m = std::max(m, std::abs(solution_owned_(i)));
  return dealii::Utilities::MPI::max(m, communicator_);
}

template <int dim>
SymmetricTensor<2, 3> QuasiStaticProblem<dim>::average_stress() const
{
  dealii::FEValues<dim> fe_values(fe_, quadrature_, dealii::update_JxW_values);
  SymmetricTensor<2, 3> sum;
  double                volume = 0;
  for (const auto &cell : dof_handler_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        fe_values.reinit(cell);
        const auto data = qp_data_.get_data(cell);
        for (unsigned int q = 0; q < quadrature_.size(); ++q)
          {
            sum += data[q]->material->stress() * fe_values.JxW(q);
            volume += fe_values.JxW(q);
          }
      }
  return dealii::Utilities::MPI::sum(sum, communicator_) / dealii::Utilities::MPI::sum(volume, communicator_);
}

template <int dim>
SymmetricTensor<2, 3> QuasiStaticProblem<dim>::average_strain() const
{
  dealii::FEValues<dim> fe_values(fe_, quadrature_, dealii::update_JxW_values);
  SymmetricTensor<2, 3> sum;
  double                volume = 0;
  for (const auto &cell : dof_handler_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        fe_values.reinit(cell);
        const auto data = qp_data_.get_data(cell);
        for (unsigned int q = 0; q < quadrature_.size(); ++q)
          {
            sum += data[q]->committed_strain * fe_values.JxW(q);
            volume += fe_values.JxW(q);
          }
      }
  return dealii::Utilities::MPI::sum(sum, communicator_) / dealii::Utilities::MPI::sum(volume, communicator_);
}

template <int dim>
double QuasiStaticProblem<dim>::displacement_l2_norm() const
{
  return solution_owned_.l2_norm();
}

template <int dim>
std::pair<double, double>
QuasiStaticProblem<dim>::displacement_error(const std::function<Tensor<1, dim>(const Point<dim> &)> &exact) const
{
  const dealii::QGauss<dim> q_error(fe_.degree + 2);
  dealii::FEValues<dim>     fe_values(fe_, q_error,
                                  dealii::update_values | dealii::update_gradients |
                                    dealii::update_quadrature_points | dealii::update_JxW_values);
  const dealii::FEValuesExtractors::Vector displacement(0);
  std::vector<Tensor<1, dim>>              u(q_error.size());
  std::vector<Tensor<2, dim>>              g(q_error.size());
  double                                   l2 = 0, h1 = 0;
  for (const auto &cell : dof_handler_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        fe_values.reinit(cell);
        fe_values[displacement].get_function_values(solution_, u);
        fe_values[displacement].get_function_gradients(solution_, g);
        for (unsigned int q = 0; q < q_error.size(); ++q)
          {
            const auto x = fe_values.quadrature_point(q);
            l2 += (u[q] - exact(x)).norm_square() * fe_values.JxW(q);
            // Exact gradient by central differences: accurate to ~1e-10, far below the errors measured.
            Tensor<2, dim> ge;
            const double   h = 1e-6 * std::max(1.0, x.norm());
            for (unsigned int j = 0; j < dim; ++j)
              {
                Point<dim> xp = x, xm = x;
                xp[j] += h;
                xm[j] -= h;
                const auto d = (exact(xp) - exact(xm)) / (2 * h);
                for (unsigned int i = 0; i < dim; ++i)
                  ge[i][j] = d[i];
              }
            h1 += (g[q] - ge).norm_square() * fe_values.JxW(q);
          }
      }
  return {std::sqrt(dealii::Utilities::MPI::sum(l2, communicator_)),
          std::sqrt(dealii::Utilities::MPI::sum(h1, communicator_))};
}

template <int dim>
void QuasiStaticProblem<dim>::pack_cell_state(const typename dealii::Triangulation<dim>::cell_iterator &cell,
                                              std::vector<char> &buffer) const
{
  for (const auto &d : qp_data_.get_data(cell))
    {
      for (unsigned int i = 0; i < 3; ++i)
        for (unsigned int j = i; j < 3; ++j)
          pack_value(buffer, d->committed_strain[i][j]);
      d->material->pack(buffer);
    }
}

template <int dim>
void QuasiStaticProblem<dim>::unpack_cell_state(const typename dealii::Triangulation<dim>::cell_iterator &cell,
                                                const std::vector<char> &buffer, std::size_t &position)
{
  for (auto &d : qp_data_.get_data(cell))
    {
      for (unsigned int i = 0; i < 3; ++i)
        for (unsigned int j = i; j < 3; ++j)
          unpack_value(buffer, position, d->committed_strain[i][j]);
      d->trial_strain = d->committed_strain;
      d->material->unpack(buffer, position);
    }
}

namespace internal
{
constexpr std::uint64_t checkpoint_magic = 0x4d454e4953435553ULL; // "MENISCUS"

/// FNV-1a, 64 bit: a checksum against truncation and damage (not against forgery).
inline std::uint64_t fnv1a(const char *data, std::size_t n)
{
  std::uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < n; ++i)
    {
      h ^= static_cast<unsigned char>(data[i]);
      h *= 1099511628211ULL;
    }
  return h;
}

struct CheckpointHeader
{
  std::uint64_t magic = checkpoint_magic;
  std::uint32_t version = checkpoint_format_version;
  std::uint32_t n_ranks = 0, rank = 0, reserved = 0;
  std::uint64_t payload_size = 0, checksum = 0;
};

inline std::string checkpoint_file(const std::string &stem, unsigned int rank)
{
  return stem + "." + std::to_string(rank) + ".checkpoint";
}

/// Reads one rank file and checks it; returns "" and the payload if sound, else the reason.
/// Another format version throws CheckpointVersionError.
inline std::string read_checkpoint_file(const std::string &file, CheckpointHeader &h, std::vector<char> &payload)
{
  std::ifstream in(file, std::ios::binary);
  if (!in)
    return "checkpoint file " + file + " is missing or cannot be opened";
  const std::vector<char> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t pos = 0;
  try
    {
      unpack_value(b, pos, h.magic);
      if (h.magic != checkpoint_magic)
        return "checkpoint file " + file + " is not a Meniscus checkpoint (wrong magic number)";
      unpack_value(b, pos, h.version);
      if (h.version != checkpoint_format_version)
        throw CheckpointVersionError("checkpoint file " + file + " has format version " + std::to_string(h.version) +
                                     "; this build reads version " + std::to_string(checkpoint_format_version) +
                                     " only (restart it with the build that wrote it, or start afresh)");
      unpack_value(b, pos, h.n_ranks);
      unpack_value(b, pos, h.rank);
      unpack_value(b, pos, h.reserved);
      unpack_value(b, pos, h.payload_size);
      unpack_value(b, pos, h.checksum);
    }
  catch (const CheckpointVersionError &)
    {
      throw;
    }
  catch (const std::runtime_error &)
    {
      return "checkpoint file " + file + " is truncated (incomplete header)";
    }
  if (b.size() - pos != h.payload_size)
    return "checkpoint file " + file + " is truncated or padded: payload of " + std::to_string(b.size() - pos) +
           " bytes, header says " + std::to_string(h.payload_size);
  if (fnv1a(b.data() + pos, h.payload_size) != h.checksum)
    return "checkpoint file " + file + " is damaged (checksum mismatch)";
  payload.assign(b.begin() + pos, b.end());
  return "";
}

/// Reads and checks every rank file of a checkpoint (the number of ranks from file 0).
inline std::string read_checkpoint_set(const std::string &stem, std::vector<std::vector<char>> &payloads)
{
  CheckpointHeader  h0;
  std::vector<char> p0;
  if (auto why = read_checkpoint_file(checkpoint_file(stem, 0), h0, p0); !why.empty())
    return why;
  payloads.assign(h0.n_ranks, {});
  payloads[0] = std::move(p0);
  for (unsigned int r = 1; r < h0.n_ranks; ++r)
    {
      CheckpointHeader h;
      if (auto why = read_checkpoint_file(checkpoint_file(stem, r), h, payloads[r]); !why.empty())
        return why;
      if (h.n_ranks != h0.n_ranks || h.rank != r)
        return "checkpoint file " + checkpoint_file(stem, r) + " belongs to another checkpoint (rank count or rank differs)";
    }
  return "";
}
} // namespace internal

template <int dim>
void QuasiStaticProblem<dim>::save_checkpoint(const std::string &stem) const
{
  dealii::TimerOutput::Scope scope(timer_, "checkpoint");
  // A run restarted from here has no previous increment to extrapolate: the uninterrupted run
  // forgets its own, so that both take the same path.
  last_dt_ = 0.0;
  const unsigned int me = dealii::Utilities::MPI::this_mpi_process(communicator_);
  std::vector<char>  p;
  pack_value(p, std::uint32_t(dim));
  pack_value(p, std::uint32_t(fe_.degree));
  pack_value(p, std::uint32_t(quadrature_.size()));
  pack_value(p, std::uint64_t(triangulation_.n_global_active_cells()));
  pack_value(p, std::uint64_t(dof_handler_.n_dofs()));
  pack_value(p, time_);
  pack_value(p, std::uint32_t(steps_done_));
  pack_value(p, std::uint8_t(partition_weights_.empty() ? 0 : 1));
  pack_value(p, std::uint64_t(triangulation_.n_locally_owned_active_cells()));
  std::vector<dealii::types::global_dof_index> dofs(fe_.n_dofs_per_cell());
  std::vector<char>                            cell_state;
  for (const auto &cell : dof_handler_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        const std::string id = cell->id().to_string();
        pack_value(p, std::uint64_t(id.size()));
        p.insert(p.end(), id.begin(), id.end());
        const auto w = partition_weights_.find(id);
        pack_value(p, std::uint32_t(w == partition_weights_.end() ? 0 : w->second));
        cell->get_dof_indices(dofs);
        pack_value(p, std::uint32_t(dofs.size()));
        std::vector<std::pair<std::uint32_t, double>> offsets;
        for (unsigned int i = 0; i < dofs.size(); ++i)
          {
            // committed_owned_ has no ghosts: the ghosted solution_ equals it here unless a step
            // is under way, which a checkpoint never is; read the ghosted copy of the committed state.
            pack_value(p, solution_(dofs[i]));
            const auto it = activation_offsets_.find(dofs[i]);
            if (it != activation_offsets_.end())
              offsets.emplace_back(i, it->second);
          }
        pack_value(p, std::uint32_t(offsets.size()));
        for (const auto &[i, v] : offsets)
          {
            pack_value(p, i);
            pack_value(p, v);
          }
        cell_state.clear();
        pack_cell_state(cell, cell_state);
        pack_value(p, std::uint64_t(cell_state.size()));
        p.insert(p.end(), cell_state.begin(), cell_state.end());
      }
  internal::CheckpointHeader h;
  h.n_ranks      = dealii::Utilities::MPI::n_mpi_processes(communicator_);
  h.rank         = me;
  h.payload_size = p.size();
  h.checksum     = internal::fnv1a(p.data(), p.size());
  std::vector<char> file;
  pack_value(file, h.magic);
  pack_value(file, h.version);
  pack_value(file, h.n_ranks);
  pack_value(file, h.rank);
  pack_value(file, h.reserved);
  pack_value(file, h.payload_size);
  pack_value(file, h.checksum);
  file.insert(file.end(), p.begin(), p.end());
  // A failed write on one rank must not leave the others waiting at the barrier.
  std::string error;
  try
    {
      write_file_atomically(internal::checkpoint_file(stem, me), std::string(file.begin(), file.end()));
    }
  catch (const std::exception &e)
    {
      error = e.what();
    }
  const unsigned int failed = dealii::Utilities::MPI::max(error.empty() ? 0u : 1u, communicator_);
  if (failed)
    throw std::runtime_error("checkpoint " + stem + " could not be written" + (error.empty() ? "" : ": " + error) +
                             "; the previous checkpoint is intact");
}

template <int dim>
std::string QuasiStaticProblem<dim>::verify_checkpoint(const std::string &stem) const
{
  std::vector<std::vector<char>> payloads;
  std::string                    why;
  unsigned int                   version_error = 0;
  try
    {
      why = internal::read_checkpoint_set(stem, payloads);
    }
  catch (const CheckpointVersionError &e)
    {
      why           = e.what();
      version_error = 1;
    }
  if (dealii::Utilities::MPI::max(version_error, communicator_))
    throw CheckpointVersionError(why.empty() ? "checkpoint " + stem + " has another format version" : why);
  const unsigned int bad = dealii::Utilities::MPI::max(why.empty() ? 0u : 1u, communicator_);
  if (bad && why.empty())
    why = "checkpoint " + stem + " is damaged on another rank";
  return bad ? why : std::string();
}

template <int dim>
void QuasiStaticProblem<dim>::load_checkpoint(const std::string &stem)
{
  if (!is_setup_)
    setup();
  std::vector<std::vector<char>> payloads;
  if (const auto why = verify_checkpoint(stem); !why.empty())
    throw std::runtime_error(why);
  if (const auto why = internal::read_checkpoint_set(stem, payloads); !why.empty())
    throw std::runtime_error(why);

  struct Record
  {
    std::size_t   file, position; // start of the dof values
    std::uint32_t weight;
  };
  std::map<std::string, Record> records;
  double                        time         = 0;
  std::uint32_t                 steps        = 0;
  std::uint8_t                  weighted     = 0;
  std::uint64_t                 global_cells = 0;
  for (std::size_t f = 0; f < payloads.size(); ++f)
    {
      const auto   &b   = payloads[f];
      std::size_t   pos = 0;
      std::uint32_t d, degree, n_q;
      std::uint64_t n_cells_global, n_dofs, n_cells;
      unpack_value(b, pos, d);
      unpack_value(b, pos, degree);
      unpack_value(b, pos, n_q);
      unpack_value(b, pos, n_cells_global);
      unpack_value(b, pos, n_dofs);
      unpack_value(b, pos, time);
      unpack_value(b, pos, steps);
      unpack_value(b, pos, weighted);
      unpack_value(b, pos, n_cells);
      if (d != dim || degree != fe_.degree || n_q != quadrature_.size() ||
          n_cells_global != triangulation_.n_global_active_cells() || n_dofs != dof_handler_.n_dofs())
        throw std::runtime_error("checkpoint " + stem + " was written for another problem or mesh (dimension " +
                                 std::to_string(d) + ", Q" + std::to_string(degree) + ", " + std::to_string(n_q) +
                                 " quadrature points, " + std::to_string(n_cells_global) + " cells, " +
                                 std::to_string(n_dofs) + " dofs)");
      global_cells = n_cells_global;
      for (std::uint64_t k = 0; k < n_cells; ++k)
        {
          std::uint64_t length;
          unpack_value(b, pos, length);
          if (pos + length > b.size())
            throw std::runtime_error("checkpoint " + stem + " is inconsistent (cell record beyond its end)");
          const std::string id(b.begin() + pos, b.begin() + pos + length);
          pos += length;
          Record r{f, 0, 0};
          unpack_value(b, pos, r.weight);
          r.position = pos;
          records[id] = r;
          // skip to the next record
          std::uint32_t n_cell_dofs, n_offsets;
          unpack_value(b, pos, n_cell_dofs);
          pos += std::size_t(n_cell_dofs) * sizeof(double);
          unpack_value(b, pos, n_offsets);
          pos += std::size_t(n_offsets) * (sizeof(std::uint32_t) + sizeof(double));
          std::uint64_t size;
          unpack_value(b, pos, size);
          pos += size;
          if (pos > b.size())
            throw std::runtime_error("checkpoint " + stem + " is inconsistent (cell state beyond its end)");
        }
    }
  if (records.size() != global_cells)
    throw std::runtime_error("checkpoint " + stem + " holds " + std::to_string(records.size()) + " of " +
                             std::to_string(global_cells) + " cells");

  // Recreate the cost-weighted partition it was written under (p4est partitions by the
  // weights alone, so the same weights give the same partition and the same assembly order).
  if (weighted && dealii::Utilities::MPI::n_mpi_processes(communicator_) > 1)
    {
      // every rank reads every file, so it knows the weights of all cells
      std::map<std::string, unsigned int> weights;
      for (const auto &[id, r] : records)
        weights[id] = std::max(1u, r.weight);
      repartition(weights);
    }

  activation_offsets_.clear();
  std::vector<dealii::types::global_dof_index> dofs(fe_.n_dofs_per_cell());
  dealii::TrilinosWrappers::MPI::Vector        offsets_owned(owned_dofs_, communicator_),
    present_owned(owned_dofs_, communicator_);
  for (const auto &cell : dof_handler_.active_cell_iterators())
    if (cell->is_locally_owned())
      {
        const auto  it = records.find(cell->id().to_string());
        if (it == records.end())
          throw std::runtime_error("checkpoint " + stem + " has no record of cell " + cell->id().to_string());
        const auto &b   = payloads[it->second.file];
        std::size_t pos = it->second.position;
        std::uint32_t n_cell_dofs, n_offsets;
        unpack_value(b, pos, n_cell_dofs);
        if (n_cell_dofs != dofs.size())
          throw std::runtime_error("checkpoint " + stem + ": cell " + it->first + " has the wrong number of dofs");
        cell->get_dof_indices(dofs);
        for (unsigned int i = 0; i < n_cell_dofs; ++i)
          {
            double v;
            unpack_value(b, pos, v);
            if (owned_dofs_.is_element(dofs[i]))
              committed_owned_(dofs[i]) = v;
          }
        unpack_value(b, pos, n_offsets);
        for (std::uint32_t k = 0; k < n_offsets; ++k)
          {
            std::uint32_t i;
            double        v;
            unpack_value(b, pos, i);
            unpack_value(b, pos, v);
            if (i >= dofs.size())
              throw std::runtime_error("checkpoint " + stem + ": bad activation offset record");
            if (owned_dofs_.is_element(dofs[i]))
              {
                offsets_owned(dofs[i]) = v;
                present_owned(dofs[i]) = 1;
              }
          }
        std::uint64_t size;
        unpack_value(b, pos, size);
        const std::size_t end = pos + size;
        unpack_cell_state(cell, b, pos);
        if (pos != end)
          throw std::runtime_error("checkpoint " + stem + ": cell " + it->first + " state has the wrong size");
      }
  committed_owned_.compress(dealii::VectorOperation::insert);
  offsets_owned.compress(dealii::VectorOperation::insert);
  present_owned.compress(dealii::VectorOperation::insert);
  // Offsets are needed on the ghost dofs too (constraints are built on relevant dofs).
  dealii::TrilinosWrappers::MPI::Vector o(owned_dofs_, relevant_dofs_, communicator_), m(o);
  o = offsets_owned;
  m = present_owned;
  for (const auto dof : relevant_dofs_)
    if (m(dof) > 0.5)
      activation_offsets_[dof] = o(dof);
  time_           = time;
  steps_done_     = steps;
  solution_owned_ = committed_owned_;
  solution_       = solution_owned_;
}

} // namespace meniscus::fem
