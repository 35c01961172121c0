// Array geometry, steering vectors, line-of-sight matrices and path loss
// (DESIGN §1.2, paper eqs. 9-12). Pure functions; thread-safe.
//
// Conventions: the AP and the AIRS are uniform linear arrays along x,
// centred on their positions; the DIRS is a uniform planar array in the x-z
// plane, element i = r * nx + c. A steering vector is
// alpha_N(u)[n] = exp(-j 2 pi / lambda * n * d * u), where u is the x
// direction cosine of the line from the array to the other end.
#pragma once

#include <complex>
#include <vector>

#include <Eigen/Core>

#include "airs/env/config.hpp"

namespace airs::env {

using Complex = std::complex<double>;
using MatrixXc = Eigen::MatrixXcd;
using VectorXc = Eigen::VectorXcd;

// Path loss in dB at distance d (metres) and its linear power gain.
double path_loss_db(const PathLossLaw& law, double distance_m);
double db_to_gain(double loss_db);

// x direction cosine of the unit vector from `from` to `to`.
double direction_cosine_x(const Vec3& from, const Vec3& to);

// alpha_N(u), eq. 12.
VectorXc steering_vector(int n, double u, double wavelength_m, double spacing_m);

// Element positions (rows of an N x 3 matrix, metres).
Eigen::MatrixX3d ula_positions(const Vec3& center, int n, double spacing_m);
// Planar array in the x-z plane: nz rows of nx columns.
Eigen::MatrixX3d upa_xz_positions(const Vec3& center, int nx, int nz, double spacing_m);
// The DIRS's columns/rows: nz is the largest divisor of n not above sqrt(n).
void upa_shape(int n, int& nx, int& nz);

// Near-field LoS between the DIRS and the AP, eq. 9:
// H[i, j] = exp(-j 2 pi / lambda (D_j^i - D_j)), N_D x M.
MatrixXc near_field_los(const Eigen::MatrixX3d& dirs_elements, const Vec3& dirs_center,
                        const Eigen::MatrixX3d& ap_antennas, double wavelength_m);

}  // namespace airs::env
