// ParaView output of a cell: grains as points (open with the "Point Gaussian" representation,
// scale by "radius") and the interaction network as lines.
#pragma once

#include <string>

#include "dem/cell.h"

namespace meniscus::dem
{
/// Grains: radius [m], velocity (fluctuation) [m/s], force [N]. Written atomically. Positions
/// are shifted by `offset` [m] (a cell shown where its Gauss point is).
void write_grains_vtu(const PeriodicCell &cell, const std::string &path, const Vec3 &offset = Vec3::Zero());
/// Contacts and bridges as lines from x_i to the image of x_j; cell data: kind (1 contact,
/// 2 bridge, 3 both), normal spring force k_n overlap [N] (positive repulsive), bridge volume
/// [m^3], capillary force [N] (negative, attractive), tangential spring force |k_t u_t| [N]
/// (Cundall-Strack contacts). Shifted by `offset` [m] like the grains.
void write_network_vtu(const PeriodicCell &cell, const std::string &path, const Vec3 &offset = Vec3::Zero());
} // namespace meniscus::dem
