// The Flea3's sensor as the renderer applies it to each ideal frame (scenes/ camera_sensor): the
// parameters of the scenario's `camera: sensor:` section (docs/rendering.md, "The sensor").
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

namespace tamar::sim {

struct CameraSensorOptions {
  bool enabled = true;            ///< false: the ideal rendered image
  double full_well_e = 10000.0;   ///< electrons at the white level (gain 1): shot noise
  double read_noise_e = 20.0;     ///< read noise, electrons rms
  bool auto_exposure = true;      ///< gain follows the scene's brightness, with a lag
  double ae_target = 0.45;        ///< mean grey level the auto exposure aims at (0..1 of white)
  double ae_time_constant_s = 0.4;  ///< first-order lag of the gain
  double gain_min = 0.5;          ///< linear gain limits (0.5 = -6 dB .. 8 = +18 dB)
  double gain_max = 8.0;
  double gain = 1.0;              ///< fixed gain when auto_exposure is off
  double vignetting = 0.25;       ///< relative brightness lost at the image corners (r^2 falloff)
  double psf_sigma_px = 0.55;     ///< optical blur (Gaussian), the lens's anti-aliasing
  bool motion_blur = true;        ///< blur from the camera's motion over exposure_s

  /// Throws std::invalid_argument naming the field.
  void validate() const {
    auto bad = [](const std::string& f, const std::string& why) {
      throw std::invalid_argument("camera.sensor." + f + ": " + why);
    };
    if (!(full_well_e >= 100.0 && full_well_e <= 1e7)) bad("full_well_e", "must be in [100, 1e7]");
    if (!(read_noise_e >= 0.0 && read_noise_e <= 1000.0)) bad("read_noise_e", "must be in [0, 1000]");
    if (!(ae_target > 0.02 && ae_target < 0.98)) bad("ae_target", "must be in (0.02, 0.98)");
    if (!(ae_time_constant_s >= 0.0 && std::isfinite(ae_time_constant_s))) bad("ae_time_constant_s", "must be >= 0");
    if (!(gain_min > 0.0 && gain_max >= gain_min && gain_max <= 64.0)) bad("gain_min/gain_max", "need 0 < min <= max <= 64");
    if (!(gain > 0.0 && gain <= 64.0)) bad("gain", "must be in (0, 64]");
    if (!(vignetting >= 0.0 && vignetting < 1.0)) bad("vignetting", "must be in [0, 1)");
    if (!(psf_sigma_px >= 0.0 && psf_sigma_px <= 5.0)) bad("psf_sigma_px", "must be in [0, 5]");
  }
};

}  // namespace tamar::sim
