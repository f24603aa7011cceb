# Minimal firmware project using firmware/invpend.cmake.
#   cmake -S firmware/example -B build/example \
#         -DCMAKE_TOOLCHAIN_FILE=firmware/example/arm-none-eabi.cmake [-DINVPEND_PRECISION=double]
#   cmake --build build/example
cmake_minimum_required(VERSION 3.13)
project(invpend_example C)

include(${CMAKE_CURRENT_LIST_DIR}/../invpend.cmake)

set(BSP ${INVPEND_ROOT}/firmware/qemu)
add_executable(invpend_example main.c board_hil.c ${BSP}/startup.c)
set_target_properties(invpend_example PROPERTIES SUFFIX ".elf" C_STANDARD 99 C_EXTENSIONS OFF)
target_compile_options(invpend_example PRIVATE -O2 -Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion -Werror)
# board_hil.c simulates the robot: link the plant too (real firmware: invpend only).
target_link_libraries(invpend_example PRIVATE invpend_sim invpend)
target_link_options(invpend_example PRIVATE --specs=rdimon.specs -nostartfiles -L${BSP} -T${BSP}/mps2_an386.ld -Wl,--gc-sections)
