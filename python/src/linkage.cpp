// Which OpenCV this module was linked against. The only source compiled once per module: the
// objects of every other source are shared by _core (the build's OpenCV) and, in a tree that also
// makes the wheel's module, _core_wheel (a static OpenCV): python/CMakeLists.txt.
#include "linkage.hpp"

namespace relalt::bind {
bool opencv_linked_shared() noexcept { return RELALT_OPENCV_SHARED != 0; }
}  // namespace relalt::bind
