// Procedural textures, generated from the seed: bark, foliage, stone, brick, hull lettering, ...
// Images are 8-bit BGR (OpenCV), tileable, row 0 at the top (t = 1 in texture coordinates).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>

#include "tamar/scenes/estuary.hpp"
#include "tamar/scenes/scene_options.hpp"

namespace tamar::scenes {

/// The texture of one material for a seed (deterministic).
cv::Mat makeTexture(Material material, std::uint64_t seed);

/// The sky as an equirectangular panorama: column = azimuth (clockwise from north, centre column
/// north... see skyDirectionToPixel), row 0 = zenith, last row = nadir. Clouds, sun, horizon haze.
cv::Mat makeSkyPanorama(const SceneOptions& options, std::uint64_t seed, int width_px = 1024);

/// Pixel (col, row) of a world ENU direction in the panorama (the mapping VTK's skybox uses:
/// u = atan2(east, north) / 2pi + 0.5, v = elevation / pi + 0.5, row = (1 - v) * height).
Eigen::Vector2d skyDirectionToPixel(const Eigen::Vector3d& dir_world, int width_px, int height_px);

/// Bilinear sample of the panorama in a world direction, BGR in [0, 1].
Eigen::Vector3f sampleSky(const cv::Mat& panorama, const Eigen::Vector3d& dir_world);

/// Unit vector to the sun (world ENU) from the options.
Eigen::Vector3d sunDirection(const SceneOptions& options);

}  // namespace tamar::scenes
