# Message types: C++ headers for the processes, a jar of the same types for lcm-spy.
file(GLOB EMS_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(EMS_LCM_HEADERS)
set(EMS_LCM_JAVA)
foreach(lcm_file ${EMS_LCM_FILES})
  get_filename_component(type_name ${lcm_file} NAME_WE)
  list(APPEND EMS_LCM_HEADERS ${gen_dir}/cpp/ems/${type_name}.hpp)
  list(APPEND EMS_LCM_JAVA ${gen_dir}/java/ems/${type_name}.java)
endforeach()

add_custom_command(
  OUTPUT ${EMS_LCM_HEADERS}
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${gen_dir}/cpp ${EMS_LCM_FILES}
  DEPENDS ${EMS_LCM_FILES}
  COMMENT "lcm-gen --cpp (ems types)")
add_custom_target(ems_lcmtypes_cpp DEPENDS ${EMS_LCM_HEADERS})

# The wire-length checker: every type's layout, embedded from the same .lcm files.
set(schemas_inc ${gen_dir}/lcm_schemas.inc)
add_custom_command(
  OUTPUT ${schemas_inc}
  COMMAND ${CMAKE_COMMAND} -DOUT=${schemas_inc} -DDIR=${CMAKE_CURRENT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_schemas.cmake
  DEPENDS ${EMS_LCM_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_schemas.cmake
  COMMENT "embedding the message layouts for the wire checker"
  VERBATIM)
add_library(lcmtypes_wire STATIC wire_check.cc ${schemas_inc})
target_include_directories(lcmtypes_wire PRIVATE ${gen_dir} PUBLIC ${PROJECT_SOURCE_DIR})

# The one image_t codec (raw RGB, JPEG): the renderer encodes, policies and logs decode.
add_library(lcmtypes_image STATIC image_codec.cc)
add_dependencies(lcmtypes_image ems_lcmtypes_cpp)
target_include_directories(lcmtypes_image SYSTEM PUBLIC ${gen_dir}/cpp)
target_include_directories(lcmtypes_image PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lcmtypes_image PRIVATE opencv::imgcodecs opencv::imgproc opencv::core)

add_library(lcmtypes INTERFACE)
add_dependencies(lcmtypes ems_lcmtypes_cpp)
target_include_directories(lcmtypes SYSTEM INTERFACE ${gen_dir}/cpp)
target_link_libraries(lcmtypes INTERFACE lcm::lcm lcmtypes_wire)

# Message <-> library conversions (robot::ArmState, learning::ActionChunk) and the
# static_asserts that tie the library's codes to the messages': above robot and
# learning, for every floor that reads or writes messages as library types.
add_library(lcmtypes_convert STATIC convert.cc)
target_link_libraries(lcmtypes_convert PUBLIC lcmtypes robot learning)

# The spy jar. Built only when a JDK and lcm.jar are present (./ems spy needs them).
find_package(Java COMPONENTS Development QUIET)
if(Java_FOUND AND LCM_JAR)
  set(jar_file ${CMAKE_BINARY_DIR}/ems_lcmtypes.jar)
  add_custom_command(
    OUTPUT ${jar_file}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${gen_dir}/java ${gen_dir}/classes
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}/java ${gen_dir}/classes
    COMMAND ${LCM_GEN} --java --jpath ${gen_dir}/java ${EMS_LCM_FILES}
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d ${gen_dir}/classes ${EMS_LCM_JAVA}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${jar_file} -C ${gen_dir}/classes .
    DEPENDS ${EMS_LCM_FILES}
    COMMENT "lcm-gen --java + javac (ems types jar for lcm-spy)")
  add_custom_target(ems_lcmtypes_jar ALL DEPENDS ${jar_file})
endif()

# lcm-gen 1.3's decode() leaves msg_hash unset when the buffer is short (it returns
# early); GCC's inliner then reports a false -Wmaybe-uninitialized in every user.
target_compile_options(lcmtypes INTERFACE -Wno-maybe-uninitialized)
