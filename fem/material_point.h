// The material-point contract: the only thing the finite-element side knows about a material.
//
// Everything at this interface is three-dimensional, whatever the dimension of the boundary
// problem: a plane-strain problem embeds its 2x2 displacement gradient into a 3x3 one (out-of-plane
// rows and columns zero) and extracts the in-plane block of stress and tangent. That lets a 3D
// material (a periodic DEM cell) sit behind a plane-strain mesh without either side knowing.
//
// Sign convention: stress is Cauchy stress, tension positive [Pa]; strain is tension positive [-].
#pragma once

#include <deal.II/base/point.h>
#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/base/tensor.h>

#include <algorithm>
#include <functional>
#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace meniscus::fem
{
using dealii::SymmetricTensor;
using dealii::Tensor;

/// What a material point returns for a trial displacement-gradient increment.
struct MaterialResponse
{
  SymmetricTensor<2, 3> stress;  ///< Cauchy stress, tension positive [Pa]
  SymmetricTensor<4, 3> tangent; ///< d stress / d strain increment [Pa]; minor symmetries only,
                                 ///< major symmetry is not assumed (non-associated flow)
};

/// Thrown by MaterialPoint::update() when an increment takes the point beyond what its model can
/// represent (a DEM cell squeezed thinner than its largest grains, a stress that is not finite).
/// Only that trial state is lost, never the committed one: the problem treats it as a failed
/// iterate of the step, on every rank alike, and cuts the step back.
class TrialStateError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// One material point. The finite-element problem holds one per quadrature point of every locally
/// owned cell and calls, per load step:
///   update(H) any number of times (Newton iterations, line search), each time with the increment
///             H = d(u - u_committed)/dX measured from the last committed state, never cumulated;
///   commit()  once the step has converged; or rollback() when the step is abandoned (cut-back).
/// A point must therefore keep its committed state untouched by update(); update() only computes a
/// trial state. This is what makes cut-back and line search safe for a history-dependent material
/// (elastoplastic law or DEM cell). update() of different points may run at the same time, on
/// several threads (QuasiStaticProblem::set_material_threads): it may change only its own point's
/// state and data that are safe to share; set_time(), commit(), rollback() and the rest are called
/// from one thread.
class MaterialPoint
{
public:
  virtual ~MaterialPoint() = default;

  /// Trial state for the displacement-gradient increment H (3x3, [-]) from the committed state.
  /// Small-strain laws use sym(H); a finite-strain law may use the incremental deformation
  /// gradient I + H.
  virtual MaterialResponse update(const Tensor<2, 3> &displacement_gradient_increment) = 0;

  /// The last trial state becomes the committed state.
  virtual void commit() = 0;

  /// Forget the trial state: the next stress() and field_values() describe the committed state.
  virtual void rollback() = 0;

  /// Stress of the latest update (or of the committed state after commit()/rollback()) [Pa].
  virtual SymmetricTensor<2, 3> stress() const = 0;

  /// Appends the committed state to `buffer` (checkpoints, migration of cells between ranks).
  virtual void pack(std::vector<char> &buffer) const = 0;
  /// Reads a committed state written by pack() from `buffer` starting at `position`, advances
  /// `position` past it.
  virtual void unpack(const std::vector<char> &buffer, std::size_t &position) = 0;

  /// Cost of this point for load balancing: any positive measure proportional to its share of
  /// the work (1 for a closed-form law; the measured update wall time for a DEM cell).
  virtual double cost() const = 0;

  /// True if the latest update() answered from an approximation that was not computed in full
  /// (a DEM cell answering from its tangent for a tiny change of increment). The problem never
  /// commits such an answer: it re-assembles with set_exact(true) first, and if that assembly
  /// is not converged the step goes on with exact answers only. Default: never.
  virtual bool approximate() const { return false; }
  /// While true, update() must answer exactly (no approximate answer).
  virtual void set_exact(bool) {}
  /// Pseudo-time t of the state the coming update() calls compute (the end of the load step
  /// being tried) [-]. A material whose properties follow the load program (the water content
  /// of a DEM cell in a wetting stage) reads it; the default ignores it.
  virtual void set_time(double) {}

  /// Names of the scalar fields this material exposes for output, with units, e.g.
  /// "equivalent_plastic_strain [-]". Same list for every point of one material.
  virtual std::vector<std::string> field_names() const = 0;
  /// Values of those fields in the latest state.
  virtual std::vector<double> field_values() const = 0;

  /// Writes files that show the committed internal state of this point (a DEM cell: its grains
  /// and its contact and bridge network), placed at `position` [m] so that they open next to
  /// the mesh, each named prefix + <what> + suffix. Returns whether the material has such a
  /// state; closed-form laws have none and write nothing (default).
  virtual bool write_snapshot(const std::string & /*prefix*/, const std::string & /*suffix*/,
                              const std::array<double, 3> & /*position*/) const
  {
    return false;
  }

  /// A fresh copy (same parameters and state).
  virtual std::unique_ptr<MaterialPoint> clone() const = 0;
};

/// How a problem obtains the material of each quadrature point: called once per point with its
/// position [m] in the reference configuration. The bvp command supplies it, which is where a
/// material of another kind (a DEM cell) plugs in.
template <int dim>
using MaterialFactory = std::function<std::unique_ptr<MaterialPoint>(const dealii::Point<dim> &)>;

/// Helpers to write trivially copyable values into a pack() buffer and read them back.
template <typename T>
void pack_value(std::vector<char> &buffer, const T &value)
{
  const char *p = reinterpret_cast<const char *>(&value);
  buffer.insert(buffer.end(), p, p + sizeof(T));
}
template <typename T>
void unpack_value(const std::vector<char> &buffer, std::size_t &position, T &value)
{
  if (position + sizeof(T) > buffer.size())
    throw std::runtime_error("material point state buffer is truncated");
  std::copy(buffer.begin() + position, buffer.begin() + position + sizeof(T),
            reinterpret_cast<char *>(&value));
  position += sizeof(T);
}
} // namespace meniscus::fem
