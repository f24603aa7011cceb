# invpend: firmware-integration file (CMake >= 3.13).  No Python needed.
#
#   set(INVPEND_PRECISION float)              # float (default) or double
#   include(path/to/invpend-codegen/firmware/invpend.cmake)
#   target_link_libraries(my_firmware PRIVATE invpend)
#
# Defines
#   invpend                  static library: the 1 ms controller and the generated
#                            functions (wip_controller.c, wip_stop.c, wip_dynamics.c, wip_trajectory.c, wip_exact.c);
#                            its include directories and -lm are PUBLIC
#   invpend_sim              static library: plant model and closed-loop stand-up
#                            (wip_plant.c, wip_standup.c), for simulation / HIL only
#   INVPEND_ROOT, INVPEND_CONTROL_SOURCES, INVPEND_SIM_SOURCES,
#   INVPEND_INCLUDE_DIRS, INVPEND_DEFINITIONS (empty: none needed; the precision
#   is chosen by the include directory generated/<precision>/)
# The firmware implements runtime_c/wip/wip_hw.h.

if(NOT DEFINED INVPEND_ROOT)
  get_filename_component(INVPEND_ROOT "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
endif()
set(INVPEND_PRECISION "float" CACHE STRING "Scalar type of the generated code: float or double")
set_property(CACHE INVPEND_PRECISION PROPERTY STRINGS float double)
if(NOT INVPEND_PRECISION STREQUAL "float" AND NOT INVPEND_PRECISION STREQUAL "double")
  message(FATAL_ERROR "INVPEND_PRECISION must be float or double, not '${INVPEND_PRECISION}'")
endif()

set(_invpend_gen "${INVPEND_ROOT}/generated/${INVPEND_PRECISION}")
set(INVPEND_CONTROL_SOURCES
    "${_invpend_gen}/wip/wip_dynamics.c"
    "${_invpend_gen}/wip/wip_trajectory.c"
    "${_invpend_gen}/wip/wip_exact.c"
    "${INVPEND_ROOT}/runtime_c/wip/wip_controller.c"
    "${INVPEND_ROOT}/runtime_c/wip/wip_stop.c")
set(INVPEND_SIM_SOURCES
    "${INVPEND_ROOT}/runtime_c/wip/wip_plant.c"
    "${INVPEND_ROOT}/runtime_c/wip/wip_standup.c")
set(INVPEND_INCLUDE_DIRS "${_invpend_gen}" "${_invpend_gen}/wip" "${INVPEND_ROOT}/runtime_c/wip")
set(INVPEND_DEFINITIONS "")

if(NOT TARGET invpend)
  add_library(invpend STATIC ${INVPEND_CONTROL_SOURCES})
  target_include_directories(invpend PUBLIC ${INVPEND_INCLUDE_DIRS})
  target_compile_definitions(invpend PUBLIC ${INVPEND_DEFINITIONS})
  set_target_properties(invpend PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  # The code never reads errno; lets sqrtf be one instruction on an FPU.
  target_compile_options(invpend PRIVATE -fno-math-errno -Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion)
  target_link_libraries(invpend PUBLIC m)

  add_library(invpend_sim STATIC ${INVPEND_SIM_SOURCES})
  set_target_properties(invpend_sim PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_options(invpend_sim PRIVATE -fno-math-errno -Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion)
  target_link_libraries(invpend_sim PUBLIC invpend)
endif()
