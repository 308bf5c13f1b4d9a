# Shared part of the Linux cross toolchains (aarch64-linux-gnu.cmake, arm-linux-gnueabihf.cmake):
# Debian's cross compilers (g++-<triplet>) and sysroot /usr/<triplet>; tests and examples run
# through qemu-user (qemu-user-static), which CTest and gtest_discover_tests pick up from
# CMAKE_CROSSCOMPILING_EMULATOR. Eigen is header-only and arch-independent: the host's copy
# (/usr/share/eigen3/cmake) serves every target. GoogleTest is built from /usr/src/googletest.
# Needs RELALT_CROSS_TRIPLET set before inclusion.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER ${RELALT_CROSS_TRIPLET}-gcc)
set(CMAKE_CXX_COMPILER ${RELALT_CROSS_TRIPLET}-g++)
set(CMAKE_FIND_ROOT_PATH /usr/${RELALT_CROSS_TRIPLET})
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-${RELALT_QEMU_ARCH}-static -L /usr/${RELALT_CROSS_TRIPLET})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)  # Eigen3Config.cmake is the host's (header-only)
