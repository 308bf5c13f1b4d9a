# armhf (ARMv7-A, hard-float VFPv3-D16: older companion boards), Debian's g++-arm-linux-gnueabihf,
# run under qemu-arm-static. The estimator only: configure with -DRELALT_ESTIMATOR_ONLY=ON.
set(CMAKE_SYSTEM_PROCESSOR armv7l)
set(RELALT_CROSS_TRIPLET arm-linux-gnueabihf)
set(RELALT_QEMU_ARCH arm)
include(${CMAKE_CURRENT_LIST_DIR}/linux-cross.cmake)
