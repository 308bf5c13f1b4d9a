#pragma once

namespace relalt::bind {
/// True when this module links a shared OpenCV (a source install: Debian's), false when OpenCV is
/// inside it (the wheel). Set per module at build time: python/CMakeLists.txt.
bool opencv_linked_shared() noexcept;
}  // namespace relalt::bind
