// Optics: the nominal camera geometry (focal length, pixel pitch per axis, frame size) and the
// conversions between pixel indices and the centred image coordinates of frames.md.
#pragma once

#include <Eigen/Core>

namespace zenith::calib {

struct Optics {
  // The seed's sensor: 160 mm lens, 6.4672 x 4.8306 mm CCD of 768 x 576 pixels.
  double focal_length_mm = 160.0;
  double pixel_pitch_x_mm = 6.4672 / 768.0;
  double pixel_pitch_y_mm = 4.8306 / 576.0;
  int width_px = 768;
  int height_px = 576;

  // Focal length in pixels along each image axis (F_x, F_y of frames.md).
  double focal_length_x_px() const { return focal_length_mm / pixel_pitch_x_mm; }
  double focal_length_y_px() const { return focal_length_mm / pixel_pitch_y_mm; }

  // Centred coordinates x = i - (W-1)/2, y = j - (H-1)/2 of pixel (col i, row j), and back.
  Eigen::Vector2d centred_from_pixel(const Eigen::Vector2d& pixel_px) const;
  Eigen::Vector2d pixel_from_centred(const Eigen::Vector2d& centred_px) const;

  // Centred coordinates of the four outer pixel centres (the frame corners).
  Eigen::Matrix<double, 2, 4> corners_centred_px() const;

  // True when every value is finite and positive.
  bool valid() const;

  bool operator==(const Optics&) const = default;
};

}  // namespace zenith::calib
