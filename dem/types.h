// Basic types of the DEM engine (Eigen only: dem/ never includes the finite-element library).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace meniscus::dem
{
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// Thrown for input a user can fix (bad parameter, unreadable file); the front end turns it into
/// exit code 2. Messages name the file or parameter, the value and what is allowed.
class InputError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// Thrown when a run cannot go on (instability, lost cell); exit code 1.
class RunError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};
} // namespace meniscus::dem
