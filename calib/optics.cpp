#include "calib/optics.h"

#include <cmath>

namespace zenith::calib {

Eigen::Vector2d Optics::centred_from_pixel(const Eigen::Vector2d& pixel_px) const {
  return {pixel_px.x() - 0.5 * (width_px - 1), pixel_px.y() - 0.5 * (height_px - 1)};
}

Eigen::Vector2d Optics::pixel_from_centred(const Eigen::Vector2d& centred_px) const {
  return {centred_px.x() + 0.5 * (width_px - 1), centred_px.y() + 0.5 * (height_px - 1)};
}

Eigen::Matrix<double, 2, 4> Optics::corners_centred_px() const {
  const double hx = 0.5 * (width_px - 1);
  const double hy = 0.5 * (height_px - 1);
  Eigen::Matrix<double, 2, 4> corners;
  corners << -hx, hx, -hx, hx,  //
      -hy, -hy, hy, hy;
  return corners;
}

bool Optics::valid() const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  return positive(focal_length_mm) && positive(pixel_pitch_x_mm) && positive(pixel_pitch_y_mm) &&
         width_px > 1 && height_px > 1;
}

}  // namespace zenith::calib
