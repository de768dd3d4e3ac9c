#include "dem/vtk.h"

#include <sstream>

#include "dem/io.h"

namespace meniscus::dem
{
namespace
{
void header(std::ostringstream &os, std::size_t n_points, std::size_t n_cells)
{
  os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
     << "<UnstructuredGrid>\n<Piece NumberOfPoints=\"" << n_points << "\" NumberOfCells=\"" << n_cells << "\">\n";
}
template <class F>
void array(std::ostringstream &os, const char *name, int n_comp, std::size_t n, F value)
{
  os << "<DataArray type=\"Float64\" Name=\"" << name << "\" NumberOfComponents=\"" << n_comp
     << "\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < n; ++k)
    {
      value(os, k);
      os << '\n';
    }
  os << "</DataArray>\n";
}
} // namespace

void write_grains_vtu(const PeriodicCell &cell, const std::string &path, const Vec3 &offset)
{
  const Grains &g = cell.grains;
  const std::size_t n = g.size();
  std::ostringstream os;
  os.precision(9);
  header(os, n, n);
  os << "<Points>\n";
  array(os, "position", 3, n, [&](auto &o, std::size_t i) {
    const Vec3 x = g.x[i] + offset;
    o << x[0] << ' ' << x[1] << ' ' << x[2];
  });
  os << "</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i)
    os << i << '\n';
  os << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i)
    os << i + 1 << '\n';
  os << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i)
    os << "1\n";
  os << "</DataArray>\n</Cells>\n<PointData Scalars=\"radius\">\n";
  array(os, "radius", 1, n, [&](auto &o, std::size_t i) { o << g.r[i]; });
  array(os, "velocity", 3, n, [&](auto &o, std::size_t i) { o << g.v[i][0] << ' ' << g.v[i][1] << ' ' << g.v[i][2]; });
  array(os, "force", 3, n, [&](auto &o, std::size_t i) { o << g.f[i][0] << ' ' << g.f[i][1] << ' ' << g.f[i][2]; });
  os << "</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  write_file_atomically(path, os.str());
}

void write_network_vtu(const PeriodicCell &cell, const std::string &path, const Vec3 &offset)
{
  const Grains &g = cell.grains;
  std::vector<std::size_t> active;
  for (std::size_t p = 0; p < cell.pairs().size(); ++p)
    if (cell.pairs()[p].state & (Pair::in_contact | Pair::has_bridge))
      active.push_back(p);
  const std::size_t m = active.size();
  std::ostringstream os;
  os.precision(9);
  header(os, 2 * m, m);
  os << "<Points>\n";
  array(os, "position", 3, 2 * m, [&](auto &o, std::size_t k) {
    const Pair &P = cell.pairs()[active[k / 2]];
    const Vec3  x = (k % 2 ? Vec3(g.x[P.i] + cell.branch(P)) : g.x[P.i]) + offset;
    o << x[0] << ' ' << x[1] << ' ' << x[2];
  });
  os << "</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < 2 * m; ++k)
    os << k << '\n';
  os << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < m; ++k)
    os << 2 * (k + 1) << '\n';
  os << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < m; ++k)
    os << "3\n";
  os << "</DataArray>\n</Cells>\n<CellData Scalars=\"kind\">\n";
  array(os, "kind", 1, m, [&](auto &o, std::size_t k) {
    const auto s = cell.pairs()[active[k]].state;
    o << ((s & Pair::in_contact) ? 1 : 0) + ((s & Pair::has_bridge) ? 2 : 0);
  });
  array(os, "normal_overlap_force", 1, m, [&](auto &o, std::size_t k) {
    const Pair &P = cell.pairs()[active[k]];
    const double gap = cell.branch(P).norm() - g.r[P.i] - g.r[P.j];
    o << (gap < 0 ? -cell.material.normal_stiffness * gap : 0.0);
  });
  array(os, "bridge_volume", 1, m, [&](auto &o, std::size_t k) {
    const std::size_t p = active[k];
    o << (p < cell.bridges().size() && (cell.pairs()[p].state & Pair::has_bridge) ? cell.bridges()[p].volume : 0.0);
  });
  // The bridge's eq. 3 force at the pair's gap, negative (attractive), 0 without a bridge.
  array(os, "capillary_force", 1, m, [&](auto &o, std::size_t k) {
    const std::size_t p = active[k];
    const Pair       &P = cell.pairs()[p];
    const double gap = cell.branch(P).norm() - g.r[P.i] - g.r[P.j];
    o << (p < cell.bridges().size() && (P.state & Pair::has_bridge) ? law::capillary_force(cell.bridges()[p].law, gap) : 0.0);
  });
  // |k_t u_t| of a Cundall-Strack contact (at most mu times its normal force); the viscous law
  // keeps no spring, so 0 there.
  array(os, "tangential_spring_force", 1, m, [&](auto &o, std::size_t k) {
    const Pair &P = cell.pairs()[active[k]];
    const bool spring = cell.material.tangential_law == TangentialLaw::cundall_strack && (P.state & Pair::in_contact);
    o << (spring ? cell.material.tangential_stiffness * P.u_t.norm() : 0.0);
  });
  os << "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  write_file_atomically(path, os.str());
}
} // namespace meniscus::dem
