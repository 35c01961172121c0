#include "airs/env/geometry.hpp"

#include <cmath>

namespace airs::env {

double path_loss_db(const PathLossLaw& law, double distance_m) {
  return law.intercept_db + law.slope_db * std::log10(distance_m);
}

double db_to_gain(double loss_db) { return std::pow(10.0, -loss_db / 10.0); }

double direction_cosine_x(const Vec3& from, const Vec3& to) {
  const Vec3 d = to - from;
  return d.x() / d.norm();
}

VectorXc steering_vector(int n, double u, double wavelength_m, double spacing_m) {
  VectorXc a(n);
  const double k = -2.0 * M_PI / wavelength_m * spacing_m * u;
  for (int i = 0; i < n; ++i) a[i] = std::polar(1.0, k * i);
  return a;
}

Eigen::MatrixX3d ula_positions(const Vec3& center, int n, double spacing_m) {
  Eigen::MatrixX3d p(n, 3);
  for (int i = 0; i < n; ++i) {
    p.row(i) = center.transpose();
    p(i, 0) += (i - (n - 1) / 2.0) * spacing_m;
  }
  return p;
}

void upa_shape(int n, int& nx, int& nz) {
  nz = static_cast<int>(std::floor(std::sqrt(static_cast<double>(n))));
  while (nz > 1 && n % nz != 0) --nz;
  nx = n / nz;
}

Eigen::MatrixX3d upa_xz_positions(const Vec3& center, int nx, int nz, double spacing_m) {
  Eigen::MatrixX3d p(nx * nz, 3);
  for (int r = 0; r < nz; ++r) {
    for (int c = 0; c < nx; ++c) {
      const int i = r * nx + c;
      p.row(i) = center.transpose();
      p(i, 0) += (c - (nx - 1) / 2.0) * spacing_m;
      p(i, 2) += (r - (nz - 1) / 2.0) * spacing_m;
    }
  }
  return p;
}

MatrixXc near_field_los(const Eigen::MatrixX3d& dirs_elements, const Vec3& dirs_center,
                        const Eigen::MatrixX3d& ap_antennas, double wavelength_m) {
  const int nd = static_cast<int>(dirs_elements.rows());
  const int m = static_cast<int>(ap_antennas.rows());
  MatrixXc h(nd, m);
  const double k = -2.0 * M_PI / wavelength_m;
  for (int j = 0; j < m; ++j) {
    const Eigen::RowVector3d aj = ap_antennas.row(j);
    const double dj = (aj - dirs_center.transpose()).norm();
    for (int i = 0; i < nd; ++i) {
      const double dji = (aj - dirs_elements.row(i)).norm();
      h(i, j) = std::polar(1.0, k * (dji - dj));
    }
  }
  return h;
}

}  // namespace airs::env
