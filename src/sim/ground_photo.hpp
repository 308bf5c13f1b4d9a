// Internal to the simulator (src/sim/): the `uav` preset's ground photograph, looked up in the
// search path sim.hpp describes (RELALT_SIM_DATA, else OPENCV_SAMPLES_DATA_PATH and Debian's
// opencv-doc folders).
#pragma once

#include "relalt/sim.hpp"

namespace relalt::sim::detail {

/// The uav preset's ground: the aerial photograph aero1.jpg as an orthophoto, or a note why not.
void use_ground_photo(Scenario& s);

}  // namespace relalt::sim::detail
