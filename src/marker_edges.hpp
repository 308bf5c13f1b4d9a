// A marker's outer edges found again at full resolution (markers.hpp, MarkerSearchOptions::
// refine_cell_fraction): the corners the intersections of lines fitted to the black border's edges.
//
// Along each side, profiles of the grey level across the edge (outward normal, bilinear samples);
// on each, the edge is where the profile crosses halfway between the dark and the bright levels
// around its steepest rise. When the marker's cells are small (under kModelCell px) the levels
// beside the edge are not plateaus: the border and the quiet zone are one cell wide, so the code
// cell inside and the ground beyond pull the halfway level, and with it the edge (~0.05 px on a
// 16-px marker, by a sign that depends on the ground: 0.6 % of h). There, once the halfway
// crossings have settled, the edge is fitted with the profile's model:
//   I(x) = U + (B − U)·Φ((x − x0 + c)/σ) + (W − B)·Φ((x − x0)/σ) + (G − W)·Φ((x − x0 − c)/σ)
// x along the outward normal, c the cell, Φ the normal CDF (a Gaussian blur σ), U the code cell,
// B the border, W the quiet zone, G what lies beyond; the levels are linear (solved for each x0),
// x0 by Newton steps on the residual, σ from the side's steepest slopes.
#pragma once

#include <array>

#include <opencv2/core.hpp>

#include "relalt/frames.hpp"

namespace relalt::detail {

/// Cells below this [px] get the profile model (at 4 px the neighbouring steps are > 4σ away).
constexpr double kModelCell = 4.0;

/// How each profile's edge is located.
enum class EdgeLocation { halfway, model };

/// The corners refined as above: each edge searched within ± `reach` px of the side through
/// `corners`, located as `how` says, `cell` the marker's cell [px]. False (corners unchanged) when
/// an edge is not clear.
bool refine_edges(const cv::Mat& grey, std::array<Vec2, 4>& corners, double reach, EdgeLocation how, double cell);

}  // namespace relalt::detail
