// A known shape from Python arguments (estimate_shape, Pipeline).
#pragma once

#include "common.hpp"
#include "relalt/shape.hpp"

namespace relalt::bind {

/// The shape from `shape` (N, 2) points [m] or `distances` (M, 3) rows (i, j, length); exactly one
/// of the two. n: the number of pixels it must match, or −1 to take N from the shape itself.
/// ValueError naming the argument (and the row) for anything estimate_shape() would reject.
KnownShape shape_arg(py::handle shape, py::handle distances, int n);

}  // namespace relalt::bind
