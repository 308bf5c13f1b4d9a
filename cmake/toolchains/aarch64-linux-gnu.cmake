# aarch64 (ARMv8-A: Jetson, Raspberry Pi CM4/5, most companion computers), Debian's
# g++-aarch64-linux-gnu, run under qemu-aarch64-static. The estimator only: configure with
# -DRELALT_ESTIMATOR_ONLY=ON (there is no aarch64 OpenCV here). docs/onboard.md.
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(RELALT_CROSS_TRIPLET aarch64-linux-gnu)
set(RELALT_QEMU_ARCH aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/linux-cross.cmake)
