# MuJoCo 2.2 from Debian. Its packaged mujocoConfig.cmake names a non-existent
# include directory (/usr/include/libqhull_r), so import the library directly.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_library(MUJOCO_LIBRARY mujoco REQUIRED)
add_library(mujoco::mujoco UNKNOWN IMPORTED)
set_target_properties(mujoco::mujoco PROPERTIES
  IMPORTED_LOCATION ${MUJOCO_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${MUJOCO_INCLUDE_DIR})

# OSMesa for off-screen rendering without a display (and without EGL, which MuJoCo's
# GL loader would try first).
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
find_library(OSMESA_LIBRARY OSMesa REQUIRED)
add_library(osmesa::osmesa UNKNOWN IMPORTED)
set_target_properties(osmesa::osmesa PROPERTIES
  IMPORTED_LOCATION ${OSMESA_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${OSMESA_INCLUDE_DIR})
